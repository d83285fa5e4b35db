#!/bin/sh
# tests/cli/study.sh — samples/study/Makefile end to end on a small study
# (RQ_STUDY_RUNS roads per kernel, se and ou, a short drive): every figure
# a valid PNG and every file the report links present; the same bytes in
# OUT for JOBS=1, JOBS=2 (make -j2), after kill -9 part-way and a rerun
# (which keeps what was finished), with GNU parallel and on a real
# single-node Slurm cluster that the test starts and stops (skipped where
# slurm-wlm or munge is absent, or without root).
. "$RQ_TOP/tests/cli/lib.sh"
# the sanitizer build is several times slower: fewer and shorter runs
if [ "${RQ_SAN:-0}" = 1 ]; then runs=${RQ_STUDY_RUNS:-2} dist=0.1
else runs=${RQ_STUDY_RUNS:-3} dist=0.3; fi
mk() { # OUT-relative make of the small study; extra VAR=VALUE arguments
	make -s -f "$TOP/samples/study/Makefile" BIN="$RQ_BIN" OUT=out/study \
	    KERNELS="se ou" RUNS=$runs SHARD=2 DISTANCE=$dist "$@"
}

# 0. the PSD of the wheel tracks (samples/study/psd.awk) against scipy's
# periodogram (symmetric Hann window, linear detrend, one-sided density;
# scipy does not double the Nyquist bin, so it is left out): two profiles
# of 300 points, a trend, a sine and noise; psd.awk prints 6 digits
awk 'BEGIN { srand(7); dx = 0.0254; print "x,y,z"; for (i = 0; i < 300; i++) for (j = 0; j < 2; j++)
    printf "%.10g,%.10g,%.10g\n", 730 + i * dx, j ? 0.9144 : -0.9144, 0.001 * i * dx + 0.004 * (rand() - 0.5) + 0.002 * sin(6.2832 * i * dx / 0.7 + j) }' > tracks.csv
awk -F, -f "$TOP/samples/study/psd.awk" tracks.csv > psd.csv
if /usr/bin/python3 -c 'import numpy, scipy' 2> /dev/null; then
	e=$(/usr/bin/python3 -c '
import numpy as np
from scipy import signal
d = np.loadtxt("tracks.csv", delimiter=",", skiprows=1)
G = []
for y in (-0.9144, 0.9144):
    z = d[np.isclose(d[:, 1], y), 2]
    f, P = signal.periodogram(z, fs=1 / 0.0254, window=signal.windows.hann(len(z), sym=True),
                              detrend="linear", scaling="density")
    G.append(P)
G = np.mean(G, axis=0)
a = np.loadtxt("psd.csv", delimiter=",", skiprows=1)
k = np.arange(1, len(z) // 2)
print("%.2g" % max(np.max(np.abs(a[:len(k), 0] - f[k]) / f[k]), np.max(np.abs(a[:len(k), 1] - G[k]) / G[k])))')
	check "study: psd.awk = scipy.signal.periodogram (Hann, linear detrend) to 1e-5 ($e)" \
	    awk -v e="$e" 'BEGIN { exit !(e != "" && e + 0 <= 1e-5) }'
else
	skip "study: numpy/scipy absent (/usr/bin/python3): psd.awk against scipy"
fi

if ! command -v gnuplot > /dev/null; then
	skip "study: gnuplot absent (Debian gnuplot-nox)"; finish
fi

# 1. JOBS=1, the reference
if mk JOBS=1 > mk1.out 2> mk1.err; then ok "study JOBS=1 runs"
else notok "study JOBS=1 runs: $(tail -n 5 mk1.err)"; finish; fi
o=out/study
n=$(ls $o/runs/se/*.csv $o/runs/ou/*.csv | wc -l)
check "study: $((2 * runs)) runs written ($n)" [ "$n" -eq $((2 * runs)) ]
grep -q "study: $((2 * runs))/$((2 * runs)) runs" mk1.err && ok "study: progress line (runs done of total)" ||
    notok "study: progress line: $(tail -c 300 mk1.err)"
bad=
for f in 5 6 7 8 9 10 11 12 14 15 16 17; do
	p=$o/fig$f.png
	# a PNG: the 8-byte signature, then the IHDR chunk
	[ "$(od -A n -t x1 -N 16 "$p" 2>/dev/null | tr -d ' \n')" = 89504e470d0a1a0a0000000d49484452 ] || bad="$bad fig$f"
done
check "study: figs 5-12 and 14-17 are PNG files${bad:+ (not:$bad)}" [ -z "$bad" ]
links=$(grep -o '\(href\|src\)="[^"]*"' $o/report.html | sed 's/^[a-z]*="//; s/"$//' | sort -u)
missing=
for l in $links; do
	case $l in /*|*:*) missing="$missing $l(absolute)"; continue ;; esac
	[ -f "$o/$l" ] || missing="$missing $l"
done
check "study: the report's $(echo "$links" | wc -w) links are relative and exist${missing:+ (not:$missing)}" [ -z "$missing" ]
for w in 'pointwise 2.5-97.5 percentile band' 'CI of the mean' 'prediction interval' 'grf-fit'; do
	grep -q "$w" $o/report.html || missing="$missing '$w'"
done
check "study: the report names its bands and programs${missing:+ (lacks$missing)}" [ -z "$missing" ]
check "study: no bare '95% CI' in the report" sh -c "! grep -q '95% CI[^ ]\|95% CI [^o]' $o/report.html"
# the numbers behind the figures: a real fit, loads of a vehicle's size
awk -F, -v n=$runs '$1 == "se.ell_x" { e = $2 } $1 == "se.del_mean" { d = $2 } $1 == "ou.heldout_coverage95" { c = $2 }
    $1 == "diff.n" { p = $2 } $1 == "diff.del_ci_lo" { lo = $2 } $1 == "diff.del_ci_hi" { hi = $2 }
    /nan|inf/ { bad = 1 }
    END { exit !(!bad && e > 0.05 && e < 2 && d > 10 && d < 1e5 && c > 0.5 && c <= 1 && p == n && lo < hi) }' $o/numbers.csv &&
    ok "study: numbers.csv holds a fitted length-scale, damage-equivalent loads, a coverage, the paired difference of $runs runs, no NaN" ||
    notok "study: numbers.csv: $(head -c 400 $o/numbers.csv)"
# the paired differences (ens-stats --paired): their mean is the SE mean
# minus the OU mean, step by step (to rounding)
awk -F, -v c=fl_lca_front_fz_mean 'FNR == 1 { f++; h = 0; r = 0 } /^#/ { next }
    !h { for (i = 1; i <= NF; i++) if ($i == c) k[f] = i; h = 1; next }
    { v[f, ++r] = $k[f]; m[f] = r; if (f == 3) { n++; d = v[1, r] - v[2, r] - $k[f]; s = v[1, r] < 0 ? -v[1, r] : v[1, r]
      if (d < 0) d = -d; if (d > 1e-9 * (s + 1)) bad++ } }
    END { exit !(n >= 5 && n == m[1] && n == m[2] && !bad) }' $o/stats-se.csv $o/stats-ou.csv $o/stats-diff.csv &&
    ok "study: stats-diff's mean load = stats-se's - stats-ou's at every step (to 1e-9)" ||
    notok "study: stats-diff's mean is not the difference of the means (or the tables' steps differ)"
mv out ref

# 2. JOBS=2: the same bytes
if mk JOBS=2 > /dev/null 2> mk2.err && diff -r ref/study out/study > diff2.txt; then
	ok "study JOBS=2 (make -j2): the same bytes as JOBS=1"
else notok "study JOBS=2: $(tail -n 3 mk2.err; head -n 5 diff2.txt)"; fi

# 3. kill -9 part-way (once the first run is written), then the same command
rm -rf out out-log
setsid make -s -f "$TOP/samples/study/Makefile" BIN="$RQ_BIN" OUT=out/study \
    KERNELS="se ou" RUNS=$runs SHARD=2 DISTANCE=$dist \
    JOBS=2 > /dev/null 2>&1 &
pg=$!
i=0
while [ $i -lt 600 ] && [ -z "$(ls out/study/runs/se 2>/dev/null)" ]; do sleep 0.1; i=$((i + 1)); done
kill -9 "-$pg" 2> /dev/null; wait $pg 2> /dev/null
sleep 0.2
if [ -f out/study/report.html ]; then
	skip "study: kill -9 came too late (the study had finished)"
else
	before=$(cd out/study && find . -type f | sort)
	stamps=$(cd out/study && find . -type f -exec stat -c '%n %i %Y' {} + | sort)
	# nothing partial: every file in OUT is one the reference has, whole
	partial=
	for f in $before; do cmp -s "out/study/$f" "ref/study/$f" || partial="$partial $f"; done
	check "study: after kill -9, OUT holds only finished files ($(echo "$before" | wc -l) of them)${partial:+ (partial:$partial)}" [ -z "$partial" ]
	if mk JOBS=2 > /dev/null 2> mk3.err && diff -r ref/study out/study > diff3.txt; then
		ok "study: rerun after kill -9 gives the same bytes"
	else notok "study: rerun after kill -9: $(tail -n 3 mk3.err; head -n 5 diff3.txt)"; fi
	kept=$(cd out/study && for f in $before; do stat -c '%n %i %Y' "$f"; done | sort)
	check "study: the rerun kept every file finished before the kill" [ "$kept" = "$stamps" ]
fi

# 4. GNU parallel
rm -rf out out-log
if ! command -v parallel > /dev/null; then
	skip "study SCHEDULER=parallel: GNU parallel absent"
elif mk SCHEDULER=parallel JOBS=2 > /dev/null 2> mk4.err && diff -r ref/study out/study > diff4.txt &&
    [ "$(grep -c . out/study-log/parallel.joblog)" -eq $((2 * runs + 1)) ]; then
	ok "study SCHEDULER=parallel: the same bytes, a joblog of $((2 * runs)) runs"
else notok "study SCHEDULER=parallel: $(tail -n 3 mk4.err; head -n 5 diff4.txt)"; fi

# 5. Slurm: a single-node cluster of our own (slurmctld, slurmd, munged
# on its own socket, ports away from the defaults), stopped at the end
slurm_stop() { # TERM, up to 15 s to exit, then KILL
	pids=$(cat "$S/slurmd.pid" "$S/slurmctld.pid" "$S/munge/munged.pid" 2>/dev/null)
	[ -n "$pids" ] && kill $pids 2> /dev/null
	i=0
	while [ $i -lt 150 ]; do
		alive=
		for p in $pids; do kill -0 "$p" 2> /dev/null && alive="$alive $p"; done
		[ -z "$alive" ] && return 0
		sleep 0.1; i=$((i + 1))
	done
	kill -9 $alive 2> /dev/null
	return 0
}
slurm_start() {
	S=$TEST_TMP/slurm
	mkdir -p "$S/munge" "$S/state" "$S/spool" || return 1
	# munged wants the directories of its socket searchable by all: add
	# the search bits only (a+x never takes a permission away)
	chmod a+x "$S" "$S/munge" "$TEST_TMP" "$(dirname "$TEST_TMP")" || return 1
	chown munge:munge "$S/munge" || return 1
	runuser -u munge -- munged --socket="$S/munge/socket" --pid-file="$S/munge/munged.pid" \
	    --log-file="$S/munge/munged.log" --seed-file="$S/munge/seed" || return 1
	h=$(hostname -s) port=$((20000 + $$ % 20000 * 2))
	cat > "$S/slurm.conf" <<-EOF
	ClusterName=roaduqtest
	SlurmctldHost=$h
	SlurmUser=root
	SlurmdUser=root
	AuthType=auth/munge
	AuthInfo=socket=$S/munge/socket
	CredType=cred/munge
	ProctrackType=proctrack/linuxproc
	TaskPlugin=task/none
	JobAcctGatherType=jobacct_gather/none
	AccountingStorageType=accounting_storage/none
	SelectType=select/cons_tres
	SelectTypeParameters=CR_Core
	StateSaveLocation=$S/state
	SlurmdSpoolDir=$S/spool
	SlurmctldPidFile=$S/slurmctld.pid
	SlurmdPidFile=$S/slurmd.pid
	SlurmctldLogFile=$S/slurmctld.log
	SlurmdLogFile=$S/slurmd.log
	SlurmctldPort=$port
	SlurmdPort=$((port + 1))
	ReturnToService=2
	MpiDefault=none
	NodeName=$h CPUs=$(nproc) State=UNKNOWN
	PartitionName=roaduq Nodes=ALL Default=YES MaxTime=INFINITE State=UP
	EOF
	SLURM_CONF=$S/slurm.conf; export SLURM_CONF
	slurmctld -f "$SLURM_CONF" && slurmd -f "$SLURM_CONF" || return 1
	i=0
	while [ $i -lt 60 ]; do
		[ "$(sinfo -h -o %T 2>/dev/null)" = idle ] && return 0
		sleep 1; i=$((i + 1))
	done
	return 1
}
rm -rf out out-log
if ! command -v slurmctld > /dev/null || ! command -v slurmd > /dev/null ||
    ! command -v sbatch > /dev/null || ! command -v munged > /dev/null; then
	skip "study SCHEDULER=slurm: slurm-wlm or munge absent"
elif [ "$(id -u)" != 0 ] || ! id munge > /dev/null 2>&1; then
	skip "study SCHEDULER=slurm: the test cluster needs root and the munge user"
elif ! slurm_start; then
	notok "study SCHEDULER=slurm: the test cluster did not start: $(tail -n 3 "$S"/*.log "$S"/munge/*.log 2>/dev/null)"
	slurm_stop
else
	if mk SCHEDULER=slurm > /dev/null 2> mk5.err && diff -r ref/study out/study > diff5.txt; then
		ok "study SCHEDULER=slurm: a job array and a merge job, the same bytes"
	else notok "study SCHEDULER=slurm: $(tail -n 3 mk5.err; head -n 5 diff5.txt; tail -n 3 out/study-log/slurm/*.out)"; fi
	ntask=$(ls out/study-log/slurm/task-*.out 2>/dev/null | wc -l)
	nshard=$(( (runs + 1) / 2 * 2 ))
	check "study SCHEDULER=slurm: one array task per shard ($ntask of $nshard)" [ "$ntask" -eq "$nshard" ]
	slurm_stop
	check "study SCHEDULER=slurm: the test cluster stopped by TERM (slurmd, slurmctld, munged: $(echo $pids))${alive:+ (alive after 15 s:$alive)}" [ -z "$alive" ]
fi
finish
