# grf-fit end to end: recovery of known hyper-parameters for every
# kernel (within 3 reported standard errors), the Kronecker and dense
# paths agreeing, the peer scikit-learn never finding a higher optimum,
# -k all ranking, units, determinism across seeds and threads, a model
# that reads back, and every bad input with a clear message.
. "$RQ_TOP/tests/cli/lib.sh"
DRAW=$RQ_BENCH/grfdraw
F=grf-fit

model() { # kernel dims extra-keys... -> a grf-model header on stdout
	k=$1 d=$2; shift 2
	printf '# format = grf-model 1\n# kernel = %s\n# dims = %s\n# mean = zero\n' "$k" "$d"
	for kv in "$@"; do printf '# %s\n' "$kv"; done
	[ "$d" = 2 ] && echo x,y,z || echo x,z
}
key() { sed -n "s/^# $1 = //p" "$2"; }

# within KEY TRUE... FILE: every component of KEY within 3 standard errors
# of the truth on the log scale (se_log = se / value)
within() {
	awk -v est="$(key "$1" "$3")" -v se="$(key "$1_se" "$3")" -v tru="$2" '
	BEGIN { n = split(est, e, ","); split(se, s, ","); split(tru, t, ",")
		for (i = 1; i <= n; i++) {
			if (s[i] == "nan" || s[i] + 0 <= 0) exit 1
			z = (log(e[i]) - log(t[i])) / (s[i] / e[i]); if (z < 0) z = -z
			if (z > 3) exit 1 }
		exit 0 }'
}

# --- recovery: 300 scattered points drawn from each kernel ---------------
i=0
# (the nn kernels on a 2 m x 1 m patch, where their parameters act: on a
# long road x~' S x~ saturates and they are barely identified)
for spec in "se|ell = 0.8,0.5" "ou|ell = 1.5,0.8" "matern12|ell = 1.2,0.6" \
    "matern32|ell = 0.9,0.7" "matern52|ell = 0.7,0.6" \
    "matern|ell = 0.8,0.6|nu = 1.2" "nn|nn_sigma = 1,1.5,1" \
    "nn-full|nn_chol = 1,0.3,1.5,-0.2,0.4,1"; do
	i=$((i + 1))
	k=${spec%%|*}; rest=${spec#*|}
	IFS='|'; set -- $rest; unset IFS
	model "$k" 2 "sigma2 = 2" "nugget = 0.01" "$@" > true.$k.grf
	case $k in nn*) box="400 2 1" ;; *) box="300 10 4" ;; esac
	"$DRAW" true.$k.grf $((200 + i)) random $box > d.$k.csv
	if ! $F -k "$k" --restarts 1 --profile no -o fit.$k.grf d.$k.csv 2> err.$k; then
		notok "$k: fit failed: $(head -c 300 err.$k)"; continue
	fi
	check "$k: sigma2 within 3 standard errors of 2" within sigma2 2 fit.$k.grf
	check "$k: nugget within 3 standard errors of 0.01" within nugget 0.01 fit.$k.grf
	case $k in
	nn) check "nn: nn_sigma within 3 standard errors" within nn_sigma 1,1.5,1 fit.$k.grf ;;
	nn-full) ;; # its Cholesky entries are not identified: t_grf_fit checks
	            # that the optimum beats the truth instead
	*) tru=$(echo "$1" | sed 's/ell = //')
	   check "$k: ell within 3 standard errors of $tru" within ell "$tru" fit.$k.grf ;;
	esac
	[ "$k" = matern ] && check "matern: nu within 3 standard errors of 1.2" within nu 1.2 fit.$k.grf
done
# --- the paper's layout: 180 x 3 slices 1.2 m apart, Kronecker path --------
model se 2 "sigma2 = 1e-4" "ell = 0.459,0.2015" "nugget = 1e-6" > paper.model
"$DRAW" paper.model 1 grid 180 3 0.0762 1.2192 > paper.csv
$F --restarts 2 -o kron.grf paper.csv 2> kron.err
check "180 x 3 grid: the Kronecker path" grep -q '^# path = kronecker 180x3$' kron.grf
check "cross-track length-scale flagged as unidentified below its optimum" \
    grep -q 'profile likelihood of ell_y is flat below the optimum' kron.err
check "  and its interval unbounded below (ell_lo = ...,0)" grep -q '^# ell_lo = [0-9.e-]*,0$' kron.grf
$F --restarts 2 --path dense --profile no -o dense.grf paper.csv 2> /dev/null
check "dense and Kronecker paths reach the same optimum (1e-7 relative)" \
    awk -v a="$(key loglik kron.grf)" -v b="$(key loglik dense.grf)" \
    'BEGIN { d = (a - b) / b; if (d < 0) d = -d; exit !(d < 1e-7) }'
check "along-track length-scale recovered within 3 standard errors" \
    awk -v e="$(key ell kron.grf | cut -d, -f1)" -v s="$(key ell_se kron.grf | cut -d, -f1)" \
    'BEGIN { z = (log(e) - log(0.459)) / (s / e); if (z < 0) z = -z; exit !(z <= 3) }'

# --- units: the same data in feet --------------------------------------------
awk -F, '/^#/ || NR == 2 { print; next } { printf "%.17g,%.17g,%.17g\n", $1 / 0.3048, $2 / 0.3048, $3 / 0.3048 }' paper.csv > paper_ft.csv
$F --units ft --restarts 2 --profile no -o ft.grf paper_ft.csv 2> /dev/null
check "--units ft: the model is in metres (ell as in metres, 1e-6)" \
    awk -v a="$(key ell ft.grf | cut -d, -f1)" -v b="$(key ell dense.grf | cut -d, -f1)" \
    'BEGIN { d = (a - b) / b; if (d < 0) d = -d; exit !(d < 1e-5) }'
check "--units ft: theta_paper = 2 (ell/0.3048)^2 in ft^2" \
    awk -v t="$(key theta_paper ft.grf | cut -d, -f1)" -v l="$(key ell ft.grf | cut -d, -f1)" \
    -v u="$(key theta_paper_units ft.grf)" 'BEGIN { x = 2 * (l / 0.3048)^2; d = (t - x) / x; if (d < 0) d = -d; exit !(d < 1e-12 && u == "ft^2") }'
{ echo '# units = ft'; grep -v '^#' paper_ft.csv; } > paper_ft2.csv
$F --restarts 2 --profile no -o ft2.grf paper_ft2.csv 2> /dev/null
check "a '# units = ft' comment does the same as --units ft" test "$(key ell ft2.grf)" = "$(key ell ft.grf)"

# --- determinism ----------------------------------------------------------------
$F -s 7 -j 1 --restarts 3 -o s1.grf d.se.csv 2>/dev/null
$F -s 7 -j 2 --restarts 3 -o s2.grf d.se.csv 2>/dev/null
$F -s 7 -j 1 --restarts 3 -o s3.grf d.se.csv 2>/dev/null
check "same seed: same bytes" cmp -s s1.grf s3.grf
check "-j 1 and -j 2: same bytes" cmp -s s1.grf s2.grf

# --- -k all ---------------------------------------------------------------------
$F -k all --restarts 1 --profile no --table rank.csv -o best.grf d.matern32.csv 2> all.err
check "-k all: a ranking table row per kernel on stderr" test "$(grep -cE '^grf-fit: (se|ou|matern12|matern32|matern52|matern|nn|nn-full) ' all.err)" -eq 8
check "-k all: --table has 8 ranked rows" test "$(grep -c '^[1-8],' rank.csv)" -eq 8
check "-k all: the model is the top row's kernel" test "$(key kernel best.grf)" = "$(sed -n 's/^1,\([^,]*\),.*/\1/p' rank.csv)"
check "-k all: selected_by recorded" grep -q '^# selected_by = bic among 8 kernels' best.grf

# --- the model reads back -------------------------------------------------------------
check "the model carries its data (n rows)" test "$(grep -vc '^#' fit.se.grf)" -eq 301
check "grfdraw reads a fitted model back" sh -c "'$DRAW' fit.se.grf 1 random 5 10 4 > /dev/null"

# --- peer: scikit-learn must not find a higher optimum ------------------------------------
if /usr/bin/python3 -c 'import sklearn' 2> /dev/null; then
	for k in se matern32; do
		model $k 2 "sigma2 = 1" "ell = 0.9,0.6" "nugget = 0.02" > peer.$k.model
		"$DRAW" peer.$k.model 5 random 150 8 4 > peer.$k.csv
		$F -k $k --profile no -o peer.$k.grf peer.$k.csv 2> /dev/null
		/usr/bin/python3 "$TOP/bench/peer_sklearn_fit.py" peer.$k.csv $k 3 > sk.$k.txt 2> /dev/null
		ours=$(key loglik peer.$k.grf); theirs=$(sed -n 's/^loglik //p' sk.$k.txt)
		check "$k: grf-fit's optimum ($ours) >= scikit-learn's ($theirs) - 1e-6 |L|" \
		    awk -v a="$ours" -v b="$theirs" 'BEGIN { t = b; if (t < 0) t = -t; exit !(a >= b - 1e-6 * t) }'
	done
else
	skip "scikit-learn not installed (python3-sklearn): peer comparison"
fi

# --- bad input ----------------------------------------------------------------------------
printf 'x,y,z\n0,0,1\n1,0,2\n' > two.csv
expect 1 '2 distinct points: at least 3 are needed' "fewer than 3 points" $F two.csv
printf 'x,y\n0,0\n' > noz.csv
expect 1 'noz.csv: missing column "z"' "missing column" $F noz.csv
printf 'x,y,z\n0,0,1\n1,0,nan\n2,1,3\n' > nan.csv
expect 1 'nan.csv:3:3: column "z": expected a number, got "nan"' "NaN value" $F nan.csv
printf 'x,y,z\n0,0,1\n1,0,inf\n2,1,3\n' > inf.csv
expect 1 'inf.csv:3:3:' "Inf value" $F inf.csv
printf 'x,y,z\n0,0,1\n1,0,1\n2,1,1\n3,1,1\n' > const.csv
expect 1 'the values are constant' "constant data" $F --mean const const.csv
printf 'x,y,z\n0,2,1\n1,2,2\n2,2,1.5\n3,2,0.5\n' > oney.csv
expect 1 'every point has the same y' "all points at one y" $F oney.csv
{ echo x,y,z; grep -v '^#' d.se.csv | sed -n 2,50p; grep -v '^#' d.se.csv | sed -n 5p; } > dup.csv
expect 0 'warning: dup.csv: 1 points at repeated locations averaged' "duplicates averaged with a warning" $F --restarts 0 --profile no dup.csv
expect 1 'dup.csv:51: duplicate location \(also on line 5\)' "--strict refuses duplicates, naming both lines" $F --strict dup.csv
expect 2 "unknown kernel 'gauss'" "unknown kernel" $F -k gauss d.se.csv
expect 2 '--nugget: auto or a variance' "negative nugget" $F --nugget -1 d.se.csv
expect 2 '--table needs -k all' "--table without -k all" $F --table t.csv d.se.csv
expect 2 'Kronecker path needs' "--path kronecker on scattered data" $F --path kronecker d.se.csv
check "a failed fit leaves no -o file" sh -c "$F -o bad.grf two.csv 2>/dev/null; test ! -e bad.grf"
# --- the shipped Belgian block: nested kernels never below their special
# cases (nn-full contains nn, matern with nu free matern12/32/52)
road-to-rgr -o bb.rgrd "$RQ_TOP/samples/roads/belgian_block.crg" 2> /dev/null
road-to-rgr -R 730/733/-1.2/1.2 -I 0.05/1.2 -f xyz bb.rgrd > bb.csv
$F -v -k all --mean const --restarts 1 --profile no --table bb-rank.csv -o bb.grf bb.csv 2> bb.err
for j in 1 2; do
	$F -j $j -k all --mean const --restarts 1 --profile no --table bb-rank$j.csv -o bb$j.grf bb.csv 2> /dev/null
done
check "Belgian block -k all: -j 1 (one chain of kernels after the other) and -j 2 (side by side) give the same model and table" \
    sh -c "cmp -s bb1.grf bb2.grf && cmp -s bb-rank1.csv bb-rank2.csv && cmp -s bb1.grf bb.grf"
llk() { awk -F, -v k="$1" '$2 == k { print $3 }' bb-rank.csv; }
atleast() { # a b: a >= b - 1e-9 |b|
	awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && b != "" && a >= b - 1e-9 * (b < 0 ? -b : b)) }'
}
check "Belgian block -k all: nn-full ($(llk nn-full)) >= nn ($(llk nn))" atleast "$(llk nn-full)" "$(llk nn)"
check "Belgian block -k all: nested kernels start from the special cases fitted before them, not fitted again" \
    sh -c "! grep -q 'first the special case' bb.err && grep -q 'nn-full: start 0 from the optimum of nn ' bb.err && grep -q 'matern: start 0 from the optimum of matern[135]2 ' bb.err"
for k in matern12 matern32 matern52; do
	check "Belgian block -k all: matern ($(llk matern)) >= $k ($(llk $k))" atleast "$(llk matern)" "$(llk $k)"
done
finish
