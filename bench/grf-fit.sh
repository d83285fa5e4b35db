#!/bin/sh
# bench/grf-fit.sh — grf-fit against scikit-learn, side by side in one run.
#  1. the paper's layout: 180 x 3 slices 1.2 m apart, SE + nugget, 5
#     restarts (grf-fit's default profile intervals, and without them for
#     equal work), against GaussianProcessRegressor(n_restarts_optimizer=5);
#  2. dense scattered data: one log-likelihood + gradient evaluation
#     against n (log-log slope), grf-fit's dense path and scikit-learn's;
#  3. Kronecker: 10^5 gridded points (500 x 200) fitted with the defaults.
#  4-6. issue 14: a real road, scattered matern32, the dense evaluation
#     against LAPACK;
#  7. the README's 603-point measurement of the Belgian block (a 5 cm x
#     1.2 m lattice): -k matern and -k all --mean const, CPU seconds.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
BIN=$(cd "$top" && cd "${RQ_BIN:-bin}" && pwd)
BENCH=$(cd "$top" && cd "${RQ_BENCH:-build/rel/bench}" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/roaduq-bench.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"
PY=/usr/bin/python3
have_sk=0; $PY -c 'import sklearn' 2>/dev/null && have_sk=1
key() { sed -n "s/^# $1 = //p" "$2"; }
secs() { /usr/bin/time -f %e -o t.txt "$@" > /dev/null 2> err.txt; cat t.txt; }

model() {
	printf '# format = grf-model 1\n# kernel = se\n# dims = 2\n# mean = zero\n'
	printf '# sigma2 = %s\n# ell = %s\n# nugget = %s\nx,y,z\n' "$1" "$2" "$3"
}

echo "== 1. the paper's layout: 180 x 3 grid, SE + nugget, 5 restarts"
model 1e-4 0.459,0.2015 1e-6 > paper.model
"$BENCH/grfdraw" paper.model 1 grid 180 3 0.0762 1.2192 > paper.csv
best=999
for r in 1 2 3 4 5; do
	s=$(secs "$BIN/grf-fit" --restarts 5 --profile no -o a.grf paper.csv)
	best=$(awk -v a="$s" -v b="$best" 'BEGIN { print (a < b) ? a : b }')
done
tp=$(secs "$BIN/grf-fit" --restarts 5 -o b.grf paper.csv)
printf '%-44s %8s s  log L %s\n' "grf-fit --restarts 5 --profile no (best of 5)" "$best" "$(key loglik a.grf)"
printf '%-44s %8s s  log L %s\n' "grf-fit --restarts 5 (with profile intervals)" "$tp" "$(key loglik b.grf)"
if [ $have_sk = 1 ]; then
	$PY "$top/bench/peer_sklearn_fit.py" paper.csv se 5 > sk.txt 2>/dev/null
	sk=$(sed -n 's/^seconds //p' sk.txt)
	printf '%-44s %8.2f s  log L %s\n' "scikit-learn n_restarts_optimizer=5" "$sk" "$(sed -n 's/^loglik //p' sk.txt)"
	echo "ratio, equal work: $(awk -v a="$sk" -v b="$best" 'BEGIN { printf "%.0f", a / b }')x faster; with the profile intervals too: $(awk -v a="$sk" -v b="$tp" 'BEGIN { printf "%.0f", a / b }')x"
	echo "optimum: grf-fit - scikit-learn = $(awk -v a="$(key loglik a.grf)" -v b="$(sed -n 's/^loglik //p' sk.txt)" 'BEGIN { printf "%.6g", a - b }') (log-likelihood units)"
else
	echo "scikit-learn not installed: peer skipped"
fi

echo "== 2. dense path: one log-likelihood + gradient evaluation vs n (2 BLAS threads)"
printf '%8s %12s %12s\n' n grf-fit scikit-learn
for n in 500 1000 2000 5000 10000; do
	g=$("$BENCH/grflik_time" $n 2 2 | cut -d' ' -f2)
	s=-
	if [ $have_sk = 1 ] && [ $n -le 5000 ]; then
		s=$($PY "$top/bench/peer_sklearn_lik.py" $n 1 | cut -d' ' -f2)
	fi
	printf '%8d %12s %12s\n' $n "$g" "$s"
	echo "$n $g" >> curve.txt
done
awk 'NR > 1 { printf "log-log slope %s..%s: %.2f\n", pn, $1, log($2 / pt) / log($1 / pn) }
	{ pn = $1; pt = $2 }' curve.txt

echo "== 3. Kronecker: 10^5 gridded points (500 x 200), default options"
model 1e-4 0.3,0.4 1e-6 > big.model
"$BENCH/grfdraw" big.model 3 grid 500 200 0.02 0.02 > big.csv
s=$(secs "$BIN/grf-fit" -o big.grf big.csv)
printf '%-44s %8s s  ell %s (true 0.3,0.4), %s\n' "grf-fit (4 restarts, profile intervals)" "$s" "$(key ell big.grf)" "$(key path big.grf)"
s=$(secs "$BIN/grf-fit" --restarts 0 --profile no -o big0.grf big.csv)
printf '%-44s %8s s\n' "grf-fit --restarts 0 --profile no" "$s"

# CPU time (user + system, all threads) of a command: the machine may be
# shared, so wall-clock times mislead; CPU time and evaluation counts do not
cpu() { /usr/bin/time -f '%U %S' -o c.txt "$@" > /dev/null 2> err.txt; awk '{ printf "%.2f", $1 + $2 }' c.txt; }
sk_row() { # label file kernel restarts
	$PY "$top/bench/peer_sklearn_fit.py" "$2" "$3" "$4" > sk.txt 2>/dev/null
	printf '%-46s %8.2f s CPU %8s evals  log L %s\n' "$1" "$(sed -n 's/^cpu_seconds //p' sk.txt)" - "$(sed -n 's/^loglik //p' sk.txt)"
}
gf_row() { # label model-file cpu
	printf '%-46s %8s s CPU %8s evals  log L %s\n' "$1" "$3" "$(key evaluations "$2")" "$(key loglik "$2")"
}

echo "== 4. a real road: the shipped Belgian block, 3 slices at the paper's spacing"
echo "   (0.0762 m along, 1.2192 m apart, x 730..740 m, elevations less their mean),"
echo "   and the same with the centre slice three times (ell_y unidentified)"
"$BIN/road-to-rgr" -o bb.rgrd "$top/samples/roads/belgian_block.crg" 2> /dev/null
"$BIN/road-to-rgr" -R 730/740/-1.2192/1.2192 -I 0.0762/1.2192 -f xyz bb.rgrd > bb.csv
awk -F, '/^#/ || $1 == "x" { next } { n++; x[n] = $1; y[n] = $2; z[n] = $3; s += $3 }
	END { print "x,y,z"; for (i = 1; i <= n; i++) printf "%s,%s,%.9g\n", x[i], y[i], z[i] - s / n }' bb.csv > bb3.csv
awk -F, 'NR == 1 { print; next } $2 + 0 == 0 { printf "%s,-1.2192,%s\n%s,0,%s\n%s,1.2192,%s\n", $1, $3, $1, $3, $1, $3 }' bb3.csv > same3.csv
for f in bb3 same3; do
	for k in se matern32; do
		c=$(cpu "$BIN/grf-fit" -k $k --restarts 5 --profile no -o $f.$k.grf $f.csv)
		gf_row "grf-fit -k $k $f ($(($(wc -l < $f.csv) - 1)) pts), 6 starts" $f.$k.grf "$c"
		u=$(key unidentified $f.$k.grf); [ -n "$u" ] && echo "   unidentified: $u (ell = $(key ell $f.$k.grf))"
		[ $have_sk = 1 ] && sk_row "scikit-learn $k, n_restarts_optimizer=5" $f.csv $k 5
	done
done

echo "== 5. scattered matern32, 400 points, 6 starts, no profiles"
printf '# format = grf-model 1\n# kernel = matern32\n# dims = 2\n# mean = zero\n# sigma2 = 1\n# ell = 0.8,0.5\n# nugget = 0.01\nx,y,z\n' > m32.model
"$BENCH/grfdraw" m32.model 5 random 400 10 4 > m32.csv
c=$(cpu "$BIN/grf-fit" -k matern32 --restarts 5 --profile no -o m32.grf m32.csv)
gf_row "grf-fit -k matern32 --restarts 5 --profile no" m32.grf "$c"
if [ $have_sk = 1 ]; then
	sk_row "scikit-learn matern32, n_restarts_optimizer=5" m32.csv matern32 5
	echo "ratio (CPU): $(awk -v a="$(sed -n 's/^cpu_seconds //p' sk.txt)" -v b="$c" 'BEGIN { printf "%.0f", a / (b > 0.005 ? b : 0.005) }')x; optimum grf-fit - scikit-learn = $(awk -v a="$(key loglik m32.grf)" -v b="$(sed -n 's/^loglik //p' sk.txt)" 'BEGIN { printf "%.6g", a - b }')"
fi

echo "== 6. dense path: one evaluation with its gradient / (dpotrf + dpotri), 1 thread"
for n in 400 600 1000; do "$BENCH/grflik_time" $n 3 1 ratio; done

echo "== 7. the README's measurement: road-to-rgr -R 730/740/-1.2/1.2 -I 0.05/1.2 (603 points)"
"$BIN/road-to-rgr" -R 730/740/-1.2/1.2 -I 0.05/1.2 -f xyz bb.rgrd > measured.csv
c=$(cpu "$BIN/grf-fit" -k matern --mean const -o me.grf measured.csv)
gf_row "grf-fit -k matern --mean const" me.grf "$c"
c=$(cpu "$BIN/grf-fit" -k all --mean const --table rank.csv -o all.grf measured.csv)
gf_row "grf-fit -k all --mean const --table rank.csv" all.grf "$c"
sed 's/^/   /' rank.csv
