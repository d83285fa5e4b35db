#!/bin/sh
# samples/demo.sh — roaduq on the shipped sample data (run by `make
# demo`), in about a minute: the real measured road
# (samples/roads/belgian_block.crg) into the toolchain and out in the
# formats simulators read; the multibody engine on Andrews' mechanism
# against the published reference; then a reduced study
# (samples/study/Makefile): the paper's coarse measurement of the road
# fitted by maximum likelihood with the SE and OU kernels, DEMO_RUNS
# posterior roads of each, the HMMWV driven over every one at 10 m/s and
# the front-left LCA bushing load's mean, bands and rainflow damage, with
# the figures and out/demo/report.html.  `make study` is the full study.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
BIN=$(cd "$top" && cd "${RQ_BIN:-bin}" && pwd)
PATH="$BIN:$PATH"
runs=${DEMO_RUNS:-24}
out=$top/out/demo
mkdir -p "$out"
cd "$top"
road=samples/roads/belgian_block.crg

echo "== 1. the measured road and every format simulators read: $road"
road-to-rgr -v -o "$out/belgian_block.rgrd" "$road"
for f in crg crg-bin rdf obj; do
	road-to-rgr -f $f -o "$out/belgian_block.$f" "$out/belgian_block.rgrd"
done

echo "== 2. the multibody engine: Andrews' squeezing mechanism at t = 0.03 s"
mbd-run -m samples/mechanisms/andrews.ini --rtol 1e-10 --atol 1e-10 \
    -c beta,theta,gamma,phi,delta,omega,epsilon -o "$out/andrews.csv"
grep -v '^#' "$out/andrews.csv" | tail -n 1 | awk -F, 'BEGIN {
	split("15.81077119629904,-15.75637105984298,0.04082224013073101,-0.5347301163226948,0.5244099658805304,0.5347301163226948,1.048080741042263", ref, ",")
	split("beta,theta,gamma,phi,delta,omega,epsilon", nm, ",") }
	{ for (i = 1; i <= 7; i++) printf "  %-8s %19.14f  reference %19.14f  error %.1e\n", nm[i], $(i + 1), ref[i], $(i + 1) - ref[i] }'

echo "== 3. the study, reduced: se and ou, $runs posterior roads each, the HMMWV over every one"
make -s -f samples/study/Makefile BIN="$BIN" OUT=out/demo/study KERNELS="se ou" RUNS="$runs" SHARD=6
n=out/demo/study/numbers.csv
v() { awk -F, -v k="$1" '$1 == k { print $2 }' "$n"; }
for k in se ou; do
	printf '  %s: ell = %.3g m along, %.3g m across; LCA load band %.0f N wide (pointwise 2.5-97.5 percentile), CI of the mean %.0f N; damage-equivalent load %.0f N (%.0f .. %.0f N across the roads)\n' \
	    "$k" "$(v $k.ell_x)" "$(v $k.ell_y)" "$(v $k.fl_lca_front_fz.width_p)" \
	    "$(v $k.fl_lca_front_fz.width_ci)" "$(v $k.del_mean)" "$(v $k.del_p2_5)" "$(v $k.del_p97_5)"
done
printf '  SE - OU run by run (same road noise): damage-equivalent load %.0f N, 95%% CI of the mean difference %.0f .. %.0f N\n' \
    "$(v diff.del_mean)" "$(v diff.del_ci_lo)" "$(v diff.del_ci_hi)"
echo "== done: open $top/out/demo/study/report.html"
