# ens-stats end to end: every column against numpy/scipy (tests/peer/
# ens_peer.py; skipped without them), merges of split ensembles byte for
# byte, the same bytes whatever the reading (chunked past --max-open,
# names from -@, a run on stdin), long = wide, resampling, the envelope's
# coverage on fresh runs, and the failure paths: each bad run named, bad
# usage (2), corrupt states, atomic -o, /dev/full, a closed pipe.
. "$RQ_TOP/tests/cli/lib.sh"
E=ens-stats
MK=${RQ_BENCH:?}/mkruns
PEER=$TOP/tests/peer/ens_peer.py
PY=/usr/bin/python3
if [ -x $PY ] && $PY -c 'import numpy, scipy' 2> /dev/null; then
	have_py=1
else
	have_py=0
fi

# --- an ensemble ---------------------------------------------------------------
mkdir r
check "mkruns: 24 runs x 400 steps x 20 channels" $MK r 24 400 20 0.001 3
set -- r/*.csv
check "the band table" sh -c "$E $* > bands.csv"
check "one row per step after metadata and header" test \
    "$(grep -vc '^#' bands.csv)" -eq 401
check "241 columns: t and 12 per channel" test \
    "$(grep -v '^#' bands.csv | head -n 1 | tr ',' '\n' | wc -l)" -eq 241
check "named stats, never a bare CI" sh -c "grep -v '^#' bands.csv | head -n 1 | tr ',' '\n' | grep -q '^fl_spring_f_ci_mean_lo$' && ! grep -v '^#' bands.csv | head -n 1 | grep -q '_ci_lo'"
check "the quantile method is named" grep -q '^# quantile_method = linear interpolation.*R type 7, numpy' bands.csv
check "metadata common to the runs is carried" grep -q '^# run.vehicle_digest = 5f2a9c$' bands.csv
check "metadata that differs is not" sh -c "! grep -q 'run.road_index' bands.csv"
check "whole-run coverage after the rows" sh -c "tail -n 40 bands.csv | grep -q '^# cg_az.inside_pi = '"

# --- against numpy / scipy ---------------------------------------------------
if [ $have_py = 1 ]; then
	$E --envelope --level 0.9 -q 0.05,0.5,0.95,0.25,1 "$@" > env.csv
	$PY "$PEER" bands env.csv 0.9 0.05,0.5,0.95,0.25,1 1 "$@"
	$E -c 'fl_lca*,fl_tire_fx,fl_spring_f,cg_az' --per-run pr.csv \
	    --summary sm.csv --rainflow m=5,neq=1e6 \
	    --iso2631 cg_az,fl_tire_fx=wd --threshold fl_lca_front_fz_del=60 \
	    --threshold cg_az_vdv=1 "$@" > /dev/null
	$PY "$PEER" metrics pr.csv sm.csv 0.95 5 1e6 cg_az=wk,fl_tire_fx=wd "$@"
else
	skip "numpy/scipy not installed (/usr/bin/python3): the peer comparisons"
fi

# --- paired differences (--paired): A_k - B_k ------------------------------------
mkdir s
check "mkruns: a second ensemble B, 24 runs (another seed)" $MK s 24 400 20 0.001 4
if [ $have_py = 1 ]; then
	$E --paired -q 0.025,0.5,0.975 "$@" s/*.csv > pb.csv
	$PY "$PEER" paired-bands pb.csv 0.95 0.025,0.5,0.975 0 "$@" s/*.csv
	$E --paired -c 'fl_lca*,cg_az' --per-run ppr.csv --summary psm.csv \
	    --rainflow m=5,neq=1e6 --iso2631 cg_az "$@" s/*.csv > /dev/null
	$PY "$PEER" paired-metrics ppr.csv psm.csv 0.95 5 1e6 cg_az=wk "$@" s/*.csv
fi
awk -F, 'FNR == 1 { f++; r = 0 } /^#/ { next } { r++ } f == 1 { a[r] = $0; next }
    { split(a[r], v, ","); if (r == 1) { print; next }
      l = $1; for (i = 2; i <= NF; i++) l = l "," sprintf("%.17g", v[i] - $i); print l }' \
    r/run-003.csv s/run-003.csv > d3.csv
$E --paired -c 'fl_lca_front_fz,cg_az' --per-run pp1.csv r/run-003.csv s/run-003.csv > /dev/null
$E -c 'fl_lca_front_fz,cg_az' --per-run pp2.csv d3.csv > /dev/null
check "--paired of one pair: the per-run metrics of the difference awk computed" \
    sh -c "grep -v '^#' pp1.csv | cut -d, -f3- > a.txt; grep -v '^#' pp2.csv | cut -d, -f3- > b.txt; cmp -s a.txt b.txt"
check "--paired: the runs named 'A - B', the pairing in the metadata" sh -c \
    "grep -q ',r/run-003.csv - s/run-003.csv,' pp1.csv && grep -q '^# run.paired = A_k - B_k: run k of the first half' pp1.csv"
$E --state pa.state --paired r/run-00[0-7].csv s/run-00[0-7].csv
$E --state pb.state --paired r/run-00[89].csv r/run-01*.csv r/run-02*.csv s/run-00[89].csv s/run-01*.csv s/run-02*.csv
$E --merge pa.state pb.state > pm.csv
$E --paired "$@" s/*.csv > pd.csv
check "--paired --state of two shards, merged: the bytes of one --paired" cmp -s pm.csv pd.csv
expect 2 '--paired: 3 runs are not two sets' "--paired: an odd number of runs" $E --paired r/run-00[0-2].csv
expect 2 '--paired pairs run files' "--paired with --merge" $E --paired --merge pa.state pb.state

# --- merging: three batches, byte for byte --------------------------------------
opts="--envelope --per-run P.csv --summary S.csv --rainflow m=4,neq=2e6,gate=5 --iso2631 cg_az --threshold fl_spring_f_del=80"
$E $(echo "$opts" | sed 's/P.csv/p1.csv/; s/S.csv/s1.csv/') -o single.csv "$@"
check "--state: batch 1 (runs 0..7)" $E --state b1.state r/run-00[0-7].csv
check "--state: batch 2 (runs 8..15)" $E --state b2.state r/run-00[89].csv r/run-01[0-5].csv
check "--state: batch 3 (runs 16..23)" $E --state b3.state r/run-01[6-9].csv r/run-02*.csv
$E $(echo "$opts" | sed 's/P.csv/p2.csv/; s/S.csv/s2.csv/') -o merged.csv --merge b1.state b2.state b3.state
check "merge of 3 batches = one run: band table byte for byte" cmp -s single.csv merged.csv
check "... per-run metrics byte for byte" cmp -s p1.csv p2.csv
check "... metric summary byte for byte" cmp -s s1.csv s2.csv
check "states merge into a state" $E --merge --state b12.state b1.state b2.state
$E $(echo "$opts" | sed 's/P.csv/p3.csv/; s/S.csv/s3.csv/') -o merged2.csv --merge b12.state b3.state
check "... and that merges to the same bytes" sh -c "cmp -s single.csv merged2.csv && cmp -s p1.csv p3.csv && cmp -s s1.csv s3.csv"
$E --merge b2.state b1.state b3.state > swapped.csv
$E r/run-00[89].csv r/run-01[0-5].csv r/run-00[0-7].csv r/run-01[6-9].csv r/run-02*.csv > swapped1.csv
check "merge order = run order of the single run" cmp -s swapped.csv swapped1.csv

# --- the same bytes however the runs are read ------------------------------------
$E "$@" > a.csv
check "--max-open 3: files read in chunks and reopened, same bytes" sh -c "$E --max-open 3 -v $* 2> v.txt > b.csv && cmp -s a.csv b.csv && grep -q 'reopen' v.txt"
check "--max-open 1: same bytes" sh -c "$E --max-open 1 $* | cmp -s a.csv -"
check "-@: names from standard input, same bytes" sh -c "ls r/*.csv | $E -@ | cmp -s a.csv -"
check "-@ after arguments" sh -c "ls r/*.csv | tail -n 23 | $E r/run-000.csv -@ | cmp -s a.csv -"
check "a run on standard input (-)" sh -c "$E r/run-000.csv - r/run-002.csv < r/run-001.csv | grep -v '^# run.road' > s.csv; $E r/run-000.csv r/run-001.csv r/run-002.csv | cmp -s - s.csv"
$E --long "$@" > long.csv
check "--long: 20 rows per step" test "$(grep -vc '^#' long.csv)" -eq $((400 * 20 + 1))
# the same numbers as the wide table, channel by channel
grep -v '^#' a.csv | awk -F, 'NR > 1 { for (c = 0; c < 20; c++) { printf "%s", $1; for (s = 2; s <= 13; s++) printf ",%s", $(1 + 12 * c + s - 1); printf "\n" } }' > w2l.txt
grep -v '^#' long.csv | awk -F, 'NR > 1 { printf "%s", $1; for (s = 3; s <= NF; s++) printf ",%s", $s; printf "\n" }' > l.txt
check "--long holds the wide table's numbers, byte for byte" cmp -s w2l.txt l.txt
check "-c globs select and order as the first run" sh -c "$E -c 'rr_*,fl_spring_f' $* | grep -v '^#' | head -n 1 | grep -q '^t,fl_spring_f_n,.*,rr_spring_f_n,'"
check "-q none: no quantile columns" sh -c "$E -q none $* | grep -v '^#' | head -n 1 | tr ',' '\n' | grep -c . | grep -qx 181"

# --- resampling ------------------------------------------------------------------
# x = 3 + 2 t on three grids: interpolation is exact, so std = 0 and the
# mean is the line at the first run's times
awk 'BEGIN { print "t,x"; for (i = 0; i <= 100; i++) printf "%.4f,%.17g\n", i * 0.01, 3 + 2 * i * 0.01 }' > g1.csv
awk 'BEGIN { print "t,x"; for (i = 0; i <= 70; i++) printf "%.6f,%.17g\n", -0.1 + i * 0.017, 3 + 2 * (-0.1 + i * 0.017) }' > g2.csv
awk 'BEGIN { print "t,x"; for (i = 0; i <= 1001; i++) printf "%.4f,%.17g\n", i * 0.001, 3 + 2 * i * 0.001 }' > g3.csv
expect 1 'g2.csv:2: t = -0.1.*g1.csv:2 has t = 0.*--resample' "different grids without --resample: the first row that differs" $E g1.csv g2.csv
check "--resample onto the first run's 101 times" sh -c "$E --resample g1.csv g2.csv g3.csv > rs.csv && test \$(grep -vc '^#' rs.csv) -eq 102"
check "... linear data interpolate exactly (std < 1e-14, mean on the line)" sh -c "grep -v '^#' rs.csv | awk -F, 'NR > 1 { if (\$4 > 1e-14 || (\$3 - (3 + 2 * \$1))^2 > 1e-26) bad++ } END { exit bad > 0 }'"
awk 'BEGIN { print "t,x"; for (i = 0; i <= 50; i++) printf "%.4f,%.17g\n", i * 0.01, i }' > short.csv
expect 1 'short.csv: ends at t = 0.5.*before the first run.s t = 0.51.*extrapolate' "--resample does not extrapolate" $E --resample g1.csv short.csv

# --- the envelope covers fresh runs --------------------------------------------------
if [ $have_py = 1 ]; then
	mkdir big
	$MK big 420 150 1 0.002 11
	$E --envelope big/run-0[0-9]*.csv > envb.csv   # runs 0..99
	cat > cover.py <<'EOF'
import sys, numpy as np
rows = [l.split(",") for l in open(sys.argv[1]) if not l.startswith("#")][1:]
lo = np.array([float(r[-2]) for r in rows]); hi = np.array([float(r[-1]) for r in rows])
fresh = [np.loadtxt(p, delimiter=",", comments="#", skiprows=6)[:, 1] for p in sys.argv[2:]]
inside = np.mean([((x >= lo) & (x <= hi)).all() for x in fresh])
print("%.4f" % inside)
EOF
	c=$($PY cover.py envb.csv big/run-1[0-9][0-9].csv big/run-2*.csv big/run-3*.csv big/run-4*.csv)
	# level 0.95 from 100 runs; 320 fresh runs: binomial sd 0.012
	check "envelope from 100 runs holds $c of 320 fresh runs whole (0.95 nominal)" awk "BEGIN { exit !($c > 0.90 && $c < 0.99) }"
	cat > pw.py <<'EOF'
import sys, numpy as np
rows = [l.split(",") for l in open(sys.argv[1]) if not l.startswith("#")][1:]
lo = np.array([float(r[11]) for r in rows]); hi = np.array([float(r[12]) for r in rows])
fresh = [np.loadtxt(p, delimiter=",", comments="#", skiprows=6)[:, 1] for p in sys.argv[2:]]
print("%.4f" % np.mean([((x >= lo) & (x <= hi)).all() for x in fresh]))
EOF
	p=$($PY pw.py envb.csv big/run-1[0-9][0-9].csv big/run-2*.csv big/run-3*.csv big/run-4*.csv)
	check "while the pointwise prediction interval holds only $p of them" awk "BEGIN { exit !($p < $c - 0.2) }"
else
	skip "numpy not installed: the envelope's coverage of fresh runs"
fi

# --- bad runs: each a clear error naming the file --------------------------------------
cp r/run-000.csv good.csv
sed 's/^t,fl_lca_front_fz,/t,fl_lca_front_FZ,/' r/run-005.csv > nochan.csv
expect 1 '^ens-stats: nochan.csv: missing column "fl_lca_front_fz" \(the header has: t, fl_lca_front_FZ' "a run with a missing channel" $E good.csv nochan.csv
awk -F, 'BEGIN { OFS = "," } NR == 20 { $4 = "nan" } { print }' r/run-001.csv > nan.csv
expect 1 '^ens-stats: nan.csv:20:4: column "fl_uca_front_fz": NaN' "a NaN names file, line and column" $E good.csv nan.csv
awk -F, 'BEGIN { OFS = "," } NR == 30 { $2 = "1.5x" } { print }' r/run-001.csv > text.csv
expect 1 '^ens-stats: text.csv:30:2: column "fl_lca_front_fz": expected a number, got "1.5x"' "a field that is not a number" $E good.csv text.csv
head -n 300 r/run-002.csv > shorter.csv
expect 1 '^ens-stats: shorter.csv: ends after 294 rows, but good.csv has more' "a shorter run" $E good.csv shorter.csv
expect 1 '^ens-stats: good.csv:301: more rows than shorter.csv \(294\)' "a longer run" $E shorter.csv good.csv
: > empty.csv
expect 1 '^ens-stats: empty.csv: empty input' "an empty file" $E good.csv empty.csv
grep '^[#t]' r/run-003.csv > header.csv
expect 1 '^ens-stats: header.csv: no data rows' "a header and no rows" $E good.csv header.csv
awk 'NR == 50 { sub(/^0\.043[0-9]*,/, "0.0431,") } { print }' r/run-004.csv > offgrid.csv
expect 1 '^ens-stats: offgrid.csv:50: t = 0.0431, but good.csv:50 has t = 0.043' "another time grid: the file and row that differ" $E good.csv offgrid.csv
awk 'NR == 60 { sub(/^0\.053[0-9]*,/, "0.052,") } { print }' r/run-004.csv > back.csv
expect 1 '^ens-stats: back.csv:60: t = 0.052 does not increase' "t that does not increase" $E back.csv good.csv
awk -F, 'BEGIN { OFS = "," } NR == 40 { NF = 10 } { print }' r/run-001.csv > ragged.csv
expect 1 '^ens-stats: ragged.csv:40: row has 10 fields, the header has 21' "a ragged row" $E good.csv ragged.csv
expect 1 'nothere.csv: No such file' "a missing file" $E good.csv nothere.csv
# quoted numbers, CRLF, blank and comment lines are CSV too
awk -F, 'BEGIN { OFS = ","; ORS = "\r\n" } NR == 10 { for (i = 1; i <= NF; i++) $i = "\"" $i "\"" } NR == 11 { $3 = " " $3 "\t" } { print } NR == 20 { print ""; print "# solver_steps = 17" }' r/run-001.csv > crlf.csv
check "CRLF, quoted fields, blank and # lines read as the plain file" sh -c "$E good.csv crlf.csv | grep -v '^# run' > q1.csv; $E good.csv r/run-001.csv | grep -v '^# run' | cmp -s - q1.csv"

# --- bad usage: exit 2 ------------------------------------------------------------------
expect 2 "-c 'zz\*' matches no channel" "-c matching nothing" $E -c 'zz*' "$@"
expect 2 "no metric 'fz_del'" "--threshold naming no metric" $E --per-run x.csv --rainflow m=5,neq=1e6 --threshold fz_del=1 "$@"
expect 2 'needs at least 19 runs' "--envelope with too few runs for the level" $E --envelope r/run-00[0-9].csv
expect 2 "'1.5' is not a probability" "-q out of [0, 1]" $E -q 0.5,1.5 "$@"
expect 2 'expected a number in \(0, 1\)' "--level 1" $E --level 1 "$@"
expect 2 'give m=SLOPE and neq=CYCLES' "--rainflow without neq" $E --rainflow m=5 "$@"
expect 2 'the weighting is wk or wd' "--iso2631 with an unknown weighting" $E --iso2631 cg_az=wb "$@"
expect 2 "matches no selected channel" "--iso2631 naming no channel" $E --per-run x.csv --iso2631 az "$@"
expect 2 'table options belong to the --merge' "--state with table options" $E --state x.state --envelope "$@"
expect 2 'do not apply' "--merge with -c" $E --merge -c fz b1.state
expect 2 'no input files' "no inputs" $E
expect 2 'the same column p2_5' "two quantiles with one column name" $E -q 0.025,0.02500000000001 "$@"
expect 2 'unrecognized|invalid option' "an unknown option" $E --bogus "$@"
check "--help shows the synopsis" sh -c "$E --help | grep -q '^usage: ens-stats'"
check "--version" sh -c "$E --version | grep -q '^ens-stats (roaduq) '"

# --- corrupt and mismatched states ----------------------------------------------------------
head -c 1000 b1.state > cut.state
expect 1 '^ens-stats: cut.state: truncated in the steps' "a truncated state" $E --merge cut.state
cp b1.state flip.state
printf '\377' | dd of=flip.state bs=1 seek=5000 conv=notrunc 2> /dev/null
expect 1 '^ens-stats: flip.state: (data CRC mismatch|step .*: .* not a finite)' "a flipped byte in the data" $E --merge flip.state
cp b1.state hdr.state
printf 'X' | dd of=hdr.state bs=1 seek=17 conv=notrunc 2> /dev/null
expect 1 '^ens-stats: hdr.state: header CRC mismatch' "a flipped byte in the header" $E --merge hdr.state
expect 1 '^ens-stats: good.csv: not an ens-state file' "a CSV given to --merge" $E --merge b1.state good.csv
$E --state few.state -c 'fl_*' r/run-00[0-3].csv
expect 1 'few.state: its channels are not those of b1.state' "states with other channels" $E --merge b1.state few.state
$E --state shortst.state shorter.csv
expect 1 'the states do not cover the same time grid' "states with other lengths" $E --merge b1.state shortst.state
if command -v script > /dev/null 2>&1; then
	script -q -e -c "$E --state /dev/tty good.csv" /dev/null > tty.out 2>&1
	rc=$?
	check "a state to a terminal is refused (status 2)" sh -c "test $rc -eq 2 && grep -q 'refusing to write binary data to a terminal' tty.out"
else
	skip "script(1) not installed: the terminal refusal"
fi

# --- outputs: atomic, full disk, closed pipe -----------------------------------------------
echo keep > out.csv
expect 1 'NaN' "failing run, -o an existing file" $E -o out.csv good.csv nan.csv
check "... the file is untouched" test "$(cat out.csv)" = keep
expect 1 'NaN' "failing run, --per-run a new file" $E --per-run new.csv -o new2.csv good.csv nan.csv
check "... no partial files" test ! -e new.csv -a ! -e new2.csv
check "... no temporary files left" test -z "$(ls -A | grep '\.tmp')"
expect 1 'No space left on device' "standard output on /dev/full" sh -c "$E $* > /dev/full"
expect 1 'No space left on device' "--per-run /dev/full" $E --per-run /dev/full -o /dev/null "$@"
sh -c "$E $*; echo \$? > pipe.rc" 2> pipe.err | head -n 1 > /dev/null
check "| head: exit status 0, no message" sh -c "test \"\$(cat pipe.rc)\" = 0 && test ! -s pipe.err"

finish
