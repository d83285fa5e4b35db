#!/bin/sh
# bench/study.sh — where the time of samples/study/Makefile goes (`make
# bench BENCH=study`): the study with its defaults (or STUDY_RUNS roads)
# phase by phase into a fresh OUT, each phase's wall, user and system
# seconds (/usr/bin/time, its child processes included): fit (the
# models), runs (grf-sample | mbd-run, make -j JOBS), reduce (shards and
# merges), figures and report; the sampler's share of the runs measured
# alone (grf-sample of 20 roads to /dev/null); the disk the study writes;
# then STUDY_MILE roads over a mile (MILE_RUNS): time and disk per run.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
BIN=$(cd "$top" && cd "${RQ_BIN:-bin}" && pwd)
PATH="$BIN:$PATH"
work=$(mktemp -d "${TMPDIR:-/tmp}/roaduq-study-bench.XXXXXX")
trap 'rm -rf "$work"' EXIT INT TERM
cd "$work"
jobs=${JOBS:-$(nproc)}
m() { make -s -f "$top/samples/study/Makefile" BIN="$BIN" OUT=out/study JOBS="$jobs" -j"$jobs" \
    ${STUDY_RUNS:+RUNS=$STUDY_RUNS} "$@"; }
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) at the start (shared with other agents)"
for phase in models runs stats figures report; do
	/usr/bin/time -f "$phase: wall %e s, user %U s, system %S s" m "$phase" 2>&1 | grep -v '^study:'
done
echo "load average $(cut -d' ' -f1-3 /proc/loadavg) at the end"
g=$(sed -n 's/^GRID_R *?= *//p' "$top/samples/study/Makefile")
/usr/bin/time -f "grf-sample alone, 20 se roads of the study grid: wall %e s, user %U s" sh -c \
    "for i in \$(seq 0 19); do grf-sample -m out/study/model-se.grf -R $g -I 0.0254/0.0508 -s 1 --index \$i -o /dev/null; done"
n=$(ls out/study/runs/*/*.csv | wc -l)
echo "disk: OUT $(du -sk out/study | cut -f1) KiB, runs $(du -sk out/study/runs | cut -f1) KiB ($n runs, $(($(du -sk out/study/runs | cut -f1) / n)) KiB each), shards $(du -sk out/study/shards | cut -f1) KiB"
if [ "${MILE_RUNS:-2}" -gt 0 ]; then
	/usr/bin/time -f "study-mile, ${MILE_RUNS:-2} roads: wall %e s, user %U s, system %S s" \
	    make -s -f "$top/samples/study/Makefile" BIN="$BIN" OUT=out/study JOBS="$jobs" -j"$jobs" \
	    MILE_RUNS="${MILE_RUNS:-2}" study-mile 2>&1 | grep -v '^study:'
	for f in out/study/mile/runs/se/*.csv; do
		echo "mile run $f: $(sed -n 's/^# steps = //p' "$f") steps, $(wc -c < "$f") bytes"
	done
	echo "mile shards: $(du -sk out/study/mile/shards | cut -f1) KiB"
fi
