#!/bin/sh
# samples/demo.sh — the roaduq study on the shipped sample data (run by
# `make demo`), as far as the programs exist: the real measured road
# (samples/roads/belgian_block.crg) into the toolchain and out in every
# format simulators read; a coarse "measurement" of it fitted by maximum
# likelihood, and the kernels ranked by the data; the multibody engine on
# Andrews' mechanism against the published reference; an ensemble of
# runs summarised by ens-stats; then the study itself: posterior roads
# drawn from the fitted model (grf-sample), the HMMWV driven over each at
# 10 m/s (mbd-run -V), and the lower-control-arm bushing load's mean,
# 95% band and rainflow damage across the roads (ens-stats).  Outputs go
# to out/demo/.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
BIN=$(cd "$top" && cd "${RQ_BIN:-bin}" && pwd)
PATH="$BIN:$PATH"
out=$top/out/demo
mkdir -p "$out"
cd "$out"
road=$top/samples/roads/belgian_block.crg

echo "== 1. the measured road: $road"
road-to-rgr -v -o belgian_block.rgrd "$road"

echo "== 2. every format simulators read"
road-to-rgr -v -f crg     -o belgian_block.crg      belgian_block.rgrd
road-to-rgr -v -f crg-bin -o belgian_block-bin.crg  belgian_block.rgrd
road-to-rgr -v -f rdf     -o belgian_block.rdf      belgian_block.rgrd
road-to-rgr -v -f obj     -o belgian_block.obj      belgian_block.rgrd
road-to-rgr -v -f xyz     -o belgian_block.csv      belgian_block.rgrd

echo "== 3. a coarse 'measurement' for grf-fit: 3 lateral slices 1.2 m apart, every 5 cm"
road-to-rgr -v -R 730/740/-1.2/1.2 -I 0.05/1.2 -f xyz -o measured.csv belgian_block.rgrd

echo "== 4. the GRF road model of that measurement, by maximum likelihood"
grf-fit --mean const -o model.grf measured.csv
sed -n 's/^# \(kernel\|sigma2\|ell\|ell_lo\|ell_hi\|nugget\|loglik\|path\) = /  \1 = /p' model.grf

echo "== 5. which correlation function do the data prefer? (5 m at 10 cm, ranked by BIC)"
road-to-rgr -R 730/735/-1.2/1.2 -I 0.1/1.2 -f xyz -o small.csv belgian_block.rgrd
grf-fit -k all --mean const --restarts 2 --profile no --table ranking.csv \
    -o best.grf small.csv

echo "== 6. the multibody engine: Andrews' squeezing mechanism at t = 0.03 s"
mbd-run -m "$top/samples/mechanisms/andrews.ini" --rtol 1e-10 --atol 1e-10 \
    -c beta,theta,gamma,phi,delta,omega,epsilon -o andrews.csv
grep -v '^#' andrews.csv | tail -n 1 | awk -F, 'BEGIN {
	split("15.81077119629904,-15.75637105984298,0.04082224013073101,-0.5347301163226948,0.5244099658805304,0.5347301163226948,1.048080741042263", ref, ",")
	split("beta,theta,gamma,phi,delta,omega,epsilon", nm, ",") }
	{ for (i = 1; i <= 7; i++) printf "  %-8s %19.14f  reference %19.14f  error %.1e\n", nm[i], $(i + 1), ref[i], $(i + 1) - ref[i] }'

echo "== 7. an ensemble: 20 pendulums released between 0.5 and 1.45 rad, summarised"
mkdir -p runs
for k in $(seq 0 19); do
	sed "s/^orientation = z 1.0$/orientation = z $(awk -v k=$k 'BEGIN { print 0.5 + 0.05 * k }')/; s/^t_end = 10$/t_end = 4/" \
	    "$top/samples/mechanisms/pendulum.ini" > runs/p$k.ini
	mbd-run -m runs/p$k.ini -c angle,energy -o runs/run-$k.csv
done
ens-stats -v --per-run per-run.csv -o bands.csv runs/run-*.csv
awk -F, '/^#/ { next } !h { for (i = 1; i <= NF; i++) c[$i] = i; h = 1; next }
	$1 + 0 == 2 {
	printf "  t = 2 s: angle mean %.4f rad, 95%% band %.4f .. %.4f, CI of the mean %.4f .. %.4f\n",
	    $c["angle_mean"], $c["angle_p2_5"], $c["angle_p97_5"], $c["angle_ci_mean_lo"], $c["angle_ci_mean_hi"] }' bands.csv

echo "== 8. posterior roads: 10 realizations of model.grf given the measurement, 20 m x 2.4 m at 2.5 cm x 5 cm"
grf-sample -v -m model.grf -R 722/742/-1.2/1.2 -I 0.025/0.05 -n 10 -s 1 -o roads.rgrd
# one realization alone through a pipe is the same road (the unit of a study)
grf-sample -m model.grf -R 722/742/-1.2/1.2 -I 0.025/0.05 --index 3 -s 1 |
    mbd-run -V "$top/samples/vehicles/hmmwv.ini" --start 726 --distance 1 -c fl_tire_fz -o pipe3.csv
mbd-run -V "$top/samples/vehicles/hmmwv.ini" -r roads.rgrd -i 3 --start 726 --distance 1 -c fl_tire_fz -o file3.csv
if [ "$(grep -v '^#' pipe3.csv | cksum)" = "$(grep -v '^#' file3.csv | cksum)" ]; then
	echo "  realization 3 through a pipe = frame 3 of the file: same tire load history"
else
	echo "  realization 3 differs between the pipe and the file" >&2; exit 1
fi

echo "== 9. the HMMWV (22 bodies, 16 bushings, enveloping tires) at 10 m/s over each road, 13.7 m"
mkdir -p vruns
seq 0 9 | xargs -P 2 -I{} mbd-run -V "$top/samples/vehicles/hmmwv.ini" -r roads.rgrd -i {} \
    --start 726 --distance 13.7 -c 'fl_lca_*_fz,fl_tire_fz,fl_spring_f,cg_az' -o vruns/run-{}.csv
awk '/^# wall_time_s/ { w += $4; n++ } END { printf "  %d runs of 1.37 s simulated (after a 1.5 s settle), %.2f s of solver wall time each\n", n, w / n }' vruns/run-*.csv

echo "== 10. the answer: the front-left LCA front bushing load across the 10 roads"
ens-stats -c fl_lca_front_fz,cg_az --per-run veh-per-run.csv --rainflow m=5,neq=1e6 \
    -o veh-bands.csv vruns/run-*.csv
awk -F, '/^#/ { next } !h { for (i = 1; i <= NF; i++) c[$i] = i; h = 1; next }
	$1 > 0.6995 && $1 < 0.7005 {
	printf "  t = 0.7 s: fl_lca_front_fz mean %.0f N, 95%% band %.0f .. %.0f N, CI of the mean %.0f .. %.0f N\n",
	    $c["fl_lca_front_fz_mean"], $c["fl_lca_front_fz_p2_5"], $c["fl_lca_front_fz_p97_5"],
	    $c["fl_lca_front_fz_ci_mean_lo"], $c["fl_lca_front_fz_ci_mean_hi"] }' veh-bands.csv
awk -F, '/^#/ { next } !h { for (i = 1; i <= NF; i++) c[$i] = i; h = 1; next }
	$1 ~ /^[0-9]+$/ { d = $c["fl_lca_front_fz_del"]; s += d; n++
	    if (n == 1 || d < lo) lo = d; if (n == 1 || d > hi) hi = d }
	END { printf "  rainflow (m = 5, 1e6 cycles): damage-equivalent load range %.0f N on average, %.0f .. %.0f N across the roads\n", s / n, lo, hi }' veh-per-run.csv

echo "== done: $out"
for f in belgian_block.rgrd belgian_block.crg belgian_block-bin.crg \
    belgian_block.rdf belgian_block.obj belgian_block.csv measured.csv \
    model.grf ranking.csv andrews.csv bands.csv per-run.csv roads.rgrd \
    veh-bands.csv veh-per-run.csv; do
	printf '  %-24s %10d bytes\n' "$f" "$(wc -c < "$f")"
done
