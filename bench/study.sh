#!/bin/sh
# bench/study.sh — where the time of samples/study/Makefile goes (`make
# bench BENCH=study`): the study with its defaults (or STUDY_RUNS roads)
# phase by phase into a fresh OUT, each phase's wall, user and system
# seconds (/usr/bin/time, its child processes included): fit (the
# models), runs (grf-sample | mbd-run, make -j JOBS), reduce (shards and
# merges), paired (the SE-OU differences and their bands), heldout (the
# kriging maps and the wheel-track PSDs), figures and report; the
# sampler's share of the runs measured alone (grf-sample of 20 roads of
# each kernel to /dev/null); the disk the study writes;
# then STUDY_MILE roads over a mile (MILE_RUNS): time and disk per run.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
BIN=$(cd "$top" && cd "${RQ_BIN:-bin}" && pwd)
PATH="$BIN:$PATH"
work=$(mktemp -d "${TMPDIR:-/tmp}/roaduq-study-bench.XXXXXX")
trap 'rm -rf "$work"' EXIT INT TERM
cd "$work"
jobs=${JOBS:-$(nproc)}
# the study's make (a command, not a function: /usr/bin/time runs it)
set -- make -s -f "$top/samples/study/Makefile" BIN="$BIN" OUT=out/study JOBS="$jobs" -j"$jobs" \
    ${STUDY_RUNS:+RUNS=$STUDY_RUNS}
o=out/study
ks=$(sed -n 's/^KERNELS *?= *//p' "$top/samples/study/Makefile")
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) at the start (shared with other agents)"
# phase TARGETS...: the make of those targets, its wall and CPU
phase() {
	name=$1; shift 1
	/usr/bin/time -f "$name: wall %e s, user %U s, system %S s" "$@" 2>&1 | grep -v '^study:'
}
phase models "$@" models
phase runs "$@" runs
phase reduce "$@" stats
phase paired "$@" $o/stats-diff.csv
phase heldout "$@" $(for k in $ks; do echo $o/krige-$k.csv $o/psd-$k.csv; done) $o/psd-scan.csv
phase figures "$@" figures
phase report "$@" report
echo "load average $(cut -d' ' -f1-3 /proc/loadavg) at the end"
g=$(sed -n 's/^GRID_R *?= *//p' "$top/samples/study/Makefile")
for k in $ks; do
	/usr/bin/time -f "grf-sample alone, 20 $k roads of the study grid: wall %e s, user %U s, system %S s" sh -c \
	    "for i in \$(seq 0 19); do grf-sample -m out/study/model-$k.grf -R $g -I 0.0254/0.0508 -s 1 --index \$i -o /dev/null; done"
done
n=$(ls out/study/runs/*/*.csv | wc -l)
echo "disk: OUT $(du -sk out/study | cut -f1) KiB, runs $(du -sk out/study/runs | cut -f1) KiB ($n runs, $(($(du -sk out/study/runs | cut -f1) / n)) KiB each), shards $(du -sk out/study/shards | cut -f1) KiB"
if [ "${MILE_RUNS:-2}" -gt 0 ]; then
	phase "study-mile, ${MILE_RUNS:-2} roads" "$@" MILE_RUNS="${MILE_RUNS:-2}" study-mile
	for f in out/study/mile/runs/se/*.csv; do
		echo "mile run $f: $(sed -n 's/^# steps = //p' "$f") steps, $(wc -c < "$f") bytes"
	done
	echo "mile shards: $(du -sk out/study/mile/shards | cut -f1) KiB"
fi
