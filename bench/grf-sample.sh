#!/bin/sh
# bench/grf-sample.sh — grf-sample's methods side by side with the peers,
# in one run, on road grids of N = 10^3 .. 10^7 points (81 lateral nodes
# at 5 cm, 4 m wide; x at 2 cm), for the SE model fitted to the Belgian
# block (sigma2 5.8e-4 m^2, ell 0.23 m x 0.69 m) and its OU twin:
#   fft, dense (N <= 6000), stream (ou), prior and conditional (data: three
#   lateral lines at y = 0.8, 2.0, 3.2 m, every 2 m along x, on the grid
#   lattice), 4 realizations each: wall and CPU seconds, points per second
#   (4 N / wall, and / CPU: the machine is shared), peak RSS;
#   scikit-learn sample_y (dense N x N covariance: runs at N <= 10^4,
#   8 N^2 bytes beyond), R RandomFields::RFsimulate (prior and
#   conditional) and gstat::krigeSimCE (conditional), one realization.
# Then the issue's goals on the 1-mile x 4 m road at 2 cm x 5 cm (6.5 M
# points): conditional draw time (fft se, stream ou) and stream's peak
# RSS (/usr/bin/time -v).
# Then issue 13, data off the grid lattice: the paper's layout (180 x 3
# points at 0.0762 m x 1.2192 m, 13.7 m long) under the mile at 2 cm x
# 5 cm (fft se, stream ou), under a 35 m x 3.2 m road at 2 cm x 5 cm,
# and under 32 M nodes at 1 cm x 2 cm (stream ou); 400 scattered points
# under 20 m x 3 m at 5 cm (--mean, --std, one draw; scikit-learn's
# predict and the R peers beside it); the same for matern32 and matern12
# (fft by the lattice's kriging), with scikit-learn's and RandomFields'
# Matern beside it; --std with 2412 data on the lattice of the mile.  CPU seconds are user + system
# from rusage (/usr/bin/time): the machine may be shared.
# Then (part nonsep) unconditional fft, whole process, for every
# stationary kernel on the mile and on a 35 m road: CPU points/s and
# rgrd size.
# GRF_SAMPLE_PARTS (default "ns mile nonsep off") picks the parts.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
BIN=$(cd "$top" && cd "${RQ_BIN:-bin}" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/roaduq-bench.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"
PY=/usr/bin/python3
# one core for everyone: the peers' BLAS too (grf-sample makes its own
# BLAS serial); compare pts/s/cpu, the machine may be shared
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
NS=${GRF_SAMPLE_NS:-"1000 10000 100000 1000000 10000000"}
PEER_TIMEOUT=${PEER_TIMEOUT:-600}
have_sk=0; $PY -c 'import sklearn' 2>/dev/null && have_sk=1
have_rf=0; Rscript -e 'suppressMessages(library(RandomFields))' 2>/dev/null && have_rf=1
have_gs=0; Rscript -e 'suppressMessages({library(gstat); library(sp)})' 2>/dev/null && have_gs=1
S2=0.00058 LX=0.23 LY=0.69 NUG=3.2e-05 DX=0.02 DY=0.05 NY=81

model() { # kernel [data.csv]
	printf '# format = grf-model 1\n# kernel = %s\n# dims = 2\n# mean = const\n' "$1"
	printf '# beta = 2.1\n# sigma2 = %s\n# ell = %s,%s\n# nugget = %s\nx,y,z\n' $S2 $LX $LY $NUG
	[ $# -lt 2 ] || sed 1d "$2"
}
data() { # nx: three lines every 2 m on the 2 cm lattice (at least 3 x's)
	awk -v nx="$1" -v dx=$DX 'BEGIN { X = (nx - 1) * dx; K = int(X / 2); if (K < 3) K = 3
		print "x,y,z"
		for (k = 0; k < K; k++) { i = int((nx - 1) * (k + 0.5) / K); x = i * dx
			printf "%.2f,0.8,%.6f\n%.2f,2,%.6f\n%.2f,3.2,%.6f\n", x, 2.1 + 0.02 * sin(x), x, 2.1 - 0.01 * cos(x), x, 2.1 + 0.015 * sin(2 * x) } }'
}
run() { # label N reps args... : wall cpu pts/s(wall) pts/s(cpu) rss
	lab=$1 n=$2 reps=$3; shift 3
	if /usr/bin/time -f '%e %U %S %M' -o t.txt "$BIN/grf-sample" "$@" -n $reps -o /dev/null 2> err.txt; then
		read -r w u s m < t.txt
		awk -v l="$lab" -v n=$n -v r=$reps -v w=$w -v u=$u -v s=$s -v m=$m 'BEGIN {
			c = u + s; printf "%-26s %9d %8.2f %8.2f %10.3g %10.3g %7.0f\n", l, n, w, c, r * n / w, r * n / (c > 0 ? c : 1e-3), m / 1024 }'
	else
		printf '%-26s %9d failed: %s\n' "$lab" $n "$(head -c 150 err.txt)"
	fi
}
peer() { # label N command... (prints the peer's seconds for one draw)
	lab=$1 n=$2; shift 2
	out=$(timeout "$PEER_TIMEOUT" "$@" 2>/dev/null | grep -E '^(seconds|failed)' | tail -n 1) || true
	[ -n "$out" ] || out="failed: no result within ${PEER_TIMEOUT} s (timeout or crash)"
	case $out in
	seconds*) set -- ${out#seconds }
		awk -v l="$lab" -v n=$n -v w=$1 -v c=$2 'BEGIN { printf "%-26s %9d %8.2f %8.2f %10.3g %10.3g\n", l, n, w, c, n / w, n / (c > 0 ? c : 1e-3) }' ;;
	*) printf '%-26s %9d %s\n' "$lab" $n "$out" ;;
	esac
}

PARTS=${GRF_SAMPLE_PARTS:-ns mile nonsep off}
part() { case " $PARTS " in *" $1 "*) return 0 ;; esac; return 1; }
model se > se.grf
model ou > ou.grf
part ns || NS=
[ -z "$NS" ] || echo "== points per second vs N (4 realizations; peers 1)"
[ -z "$NS" ] || printf '%-26s %9s %8s %8s %10s %10s %7s\n' method N wall_s cpu_s pts/s pts/s/cpu rss_MB
for N in $NS; do
	nx=$(( (N + NY / 2) / NY )); [ $nx -ge 2 ] || nx=2
	X=$(awk -v n=$nx -v d=$DX 'BEGIN { printf "%.2f", (n - 1) * d }')
	G="-R 0/$X/0/4 -I $DX/$DY"
	pts=$((nx * NY))
	data $nx > d.csv
	model se d.csv > sec.grf
	model ou d.csv > ouc.grf
	run "fft se prior" $pts 4 -m se.grf $G --prior --method fft
	run "fft se conditional" $pts 4 -m sec.grf $G --method fft
	run "stream ou prior" $pts 4 -m ou.grf $G --prior --method stream
	run "stream ou conditional" $pts 4 -m ouc.grf $G --method stream
	run "fft ou prior" $pts 4 -m ou.grf $G --prior --method fft
	if [ $pts -le 6000 ]; then
		run "dense se prior" $pts 4 -m se.grf $G --prior --method dense
		run "dense se conditional" $pts 4 -m sec.grf $G --method dense
	fi
	if [ $have_sk = 1 ]; then
		if [ $pts -le 11000 ]; then
			peer "sklearn sample_y prior" $pts $PY "$top/bench/peer_sklearn_sample.py" $nx $NY $DX $DY $S2 $LX $LY
			peer "sklearn sample_y cond." $pts $PY "$top/bench/peer_sklearn_sample.py" $nx $NY $DX $DY $S2 $LX $LY d.csv $NUG
		else
			awk -v n=$pts 'BEGIN { printf "%-26s %9d not run: the covariance alone is %.0f GiB\n", "sklearn sample_y", n, 8 * n * n / 2^30 }'
		fi
	else
		echo "scikit-learn not installed: peer skipped"
	fi
	if [ $have_rf = 1 ] && [ $pts -le 1100000 ]; then
		peer "RandomFields prior" $pts Rscript "$top/bench/peer_r_sample.R" rf $nx $NY $DX $DY $S2 $LX $LY
		[ $pts -gt 1100 ] || peer "RandomFields conditional" $pts Rscript "$top/bench/peer_r_sample.R" rf $nx $NY $DX $DY $S2 $LX $LY d.csv $NUG
	fi
	if [ $have_gs = 1 ] && [ $pts -le 1100000 ]; then
		peer "gstat krigeSimCE cond." $pts Rscript "$top/bench/peer_r_sample.R" gstat $nx $NY $DX $DY $S2 $LX $LY d.csv $NUG
	fi
done

if part mile; then
echo "== the 1-mile x 4 m road at 2 cm x 5 cm, conditional, one realization"
nx=80468
data $nx > road.csv
model se road.csv > road_se.grf
model ou road.csv > road_ou.grf
echo "data: $(($(wc -l < road.csv) - 1)) points (three lines every 2 m)"
for m in "fft road_se.grf" "stream road_ou.grf"; do
	set -- $m
	/usr/bin/time -v "$BIN/grf-sample" -v -m $2 -R 0/1609.34/0/4 -I $DX/$DY --method $1 -o road.rgrd 2> tv.txt
	printf '%-8s %s: %s s wall, %s s user, peak RSS %s MB\n' $1 $2 \
	    "$(sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' tv.txt)" \
	    "$(sed -n 's/.*User time (seconds): //p' tv.txt)" \
	    "$(awk '/Maximum resident set size/ { printf "%.0f", $NF / 1024 }' tv.txt)"
	grep 'grf-sample:' tv.txt | sed 's/^/    /'
done
fi

if part nonsep; then
# issue 13 (issue 4's open item): unconditional fft on the mile at 2 cm x
# 5 cm (6.5 M nodes, -n 2) and on a 35 m road (1751 x 81 nodes, -n 10)
# for every stationary kernel (the model's sigma2 and ell; matern with
# nu = 1.2): the non-separable ones on a cross-track circle per x
# frequency, se and ou separable.  Whole process, realizations written
# as rgrd (default zlib settings of rgrd(5)): CPU points/s (points /
# user + sys, set-up included) and the file's size
echo "== unconditional fft, whole process: mile x 4 m at 2 x 5 cm (6.5 M nodes) -n 2, 35 x 4 m (142 k nodes) -n 10"
printf '%-9s %-5s %8s %10s %8s %9s  %s\n' kernel road cpu_s pts/s/cpu rss_MB size_MB embedding
for k in se ou matern12 matern32 matern52 matern; do
	printf '# format = grf-model 1\n# kernel = %s\n# dims = 2\n# mean = const\n# beta = 2.1\n# sigma2 = %s\n# ell = %s,%s\n# nugget = %s\n' $k $S2 $LX $LY $NUG > p_$k.grf
	[ $k != matern ] || echo '# nu = 1.2' >> p_$k.grf
	echo 'x,y,z' >> p_$k.grf
	for road in "mile 1609.344 2 80468" "35m 35 10 1751"; do
		set -- $road
		if /usr/bin/time -f '%e %U %S %M' -o t.txt "$BIN/grf-sample" -v -m p_$k.grf -R 0/$2/0/4 -I $DX/$DY --prior --method fft -n $3 -o road.rgrd 2> err.txt; then
			read -r w u s m < t.txt
			awk -v k=$k -v r=$1 -v n=$(($3 * $4 * 81)) -v u=$u -v s=$s -v m=$m -v b=$(wc -c < road.rgrd) -v e="$(sed -n 's/.*circulant embedding \([0-9]* x [0-9.]*\).*/\1/p' err.txt)" 'BEGIN {
				printf "%-9s %-5s %8.2f %10.3g %8.0f %9.1f  %s\n", k, r, u + s, n / (u + s), m / 1024, b / 1e6, e }'
		else
			printf '%-9s %-5s failed: %s\n' $k $1 "$(head -c 150 err.txt)"
		fi
	done
done
fi

part off || exit 0
# one run: label, then grf-sample's arguments; wall, CPU (user + sys),
# peak RSS and grf-sample's own -v lines
one() {
	lab=$1; shift
	if /usr/bin/time -f '%e %U %S %M' -o t.txt "$BIN/grf-sample" -v "$@" 2> err.txt; then
		read -r w u s m < t.txt
		awk -v l="$lab" -v w=$w -v u=$u -v s=$s -v m=$m 'BEGIN { printf "%-34s %7.2f %7.2f %7.0f\n", l, w, u + s, m / 1024 }'
		grep 'method' err.txt | sed 's/.*method \([a-z]*\) (\(.*\)); set-up \(.*\)/    \1: \2; set-up \3/' | cut -c 1-220
	else
		printf '%-34s failed: %s\n' "$lab" "$(head -c 200 err.txt)"
	fi
}
echo "== issue 13: data off the grid lattice (wall s, CPU s = user + sys, peak RSS MB)"
awk 'BEGIN { print "x,y,z"; for (j = 0; j < 3; j++) for (i = 0; i < 180; i++) { x = 0.3 + i * 0.0762; y = 0.8 + j * 1.2192
	printf "%.4f,%.4f,%.6f\n", x, y, 2.1 + 0.02 * sin(3 * x + j) } }' > paper.csv
awk 'BEGIN { print "x,y,z"; s = 12345; for (i = 0; i < 400; i++) { s = (s * 1103515245 + 12345) % 2147483648; x = 20 * s / 2147483648
	s = (s * 1103515245 + 12345) % 2147483648; y = 3 * s / 2147483648; printf "%.5f,%.5f,%.6f\n", x, y, 2.1 + 0.02 * sin(3 * x + y) } }' > scat.csv
model se paper.csv > pse.grf
model ou paper.csv > pou.grf
model se scat.csv > sse.grf
printf '%-34s %7s %7s %7s\n' case wall_s cpu_s rss_MB
one "mile 2x5 cm, paper layout, fft se" -m pse.grf -R 0/1609.344/0/4 -I 0.02/0.05 --method fft -o road.rgrd
one "mile 2x5 cm, paper layout, stream ou" -m pou.grf -R 0/1609.344/0/4 -I 0.02/0.05 --method stream -o road.rgrd
one "mile 2x5 cm, paper layout, fft ou" -m pou.grf -R 0/1609.344/0/4 -I 0.02/0.05 --method fft -o road.rgrd
one "mile 1x2 cm (32 M), stream ou" -m pou.grf -R 0/1609.344/0/4 -I 0.01/0.02 --method stream -o road.rgrd
one "35x3.2 m 2x5 cm, paper, fft se" -m pse.grf -R 0/35/0/3.2 -I 0.02/0.05 -o road.rgrd
one "35x3.2 m 2x5 cm, paper, --mean --std" -m pse.grf -R 0/35/0/3.2 -I 0.02/0.05 --mean --std -o road.rgrd
one "400 scattered 20x3 m 5 cm, --mean" -m sse.grf -R 0/20/0/3 -I 0.05 --mean -o road.rgrd
one "400 scattered 20x3 m 5 cm, --std" -m sse.grf -R 0/20/0/3 -I 0.05 --std -o road.rgrd
one "400 scattered 20x3 m 5 cm, 1 draw" -m sse.grf -R 0/20/0/3 -I 0.05 -n 1 -o road.rgrd
# the 2-D Euclidean Matern family off the lattice: the lattice's kriging
# plus its exact residual (the interpolant cannot meet the goal)
model matern32 paper.csv > pm32.grf
model matern12 paper.csv > pm12.grf
model matern32 scat.csv > sm32.grf
model matern12 scat.csv > sm12.grf
one "35x3.2 m 2x5 cm, paper, fft matern32" -m pm32.grf -R 0/35/0/3.2 -I 0.02/0.05 -o road.rgrd
one "35x3.2 m 2x5 cm, paper, fft matern12" -m pm12.grf -R 0/35/0/3.2 -I 0.02/0.05 -o road.rgrd
one "mile 2x5 cm, paper layout, fft matern32" -m pm32.grf -R 0/1609.344/0/4 -I 0.02/0.05 -o road.rgrd
one "400 scattered, matern32, --mean" -m sm32.grf -R 0/20/0/3 -I 0.05 --mean -o road.rgrd
one "400 scattered, matern32, --std" -m sm32.grf -R 0/20/0/3 -I 0.05 --std -o road.rgrd
one "400 scattered, matern32, 1 draw" -m sm32.grf -R 0/20/0/3 -I 0.05 -n 1 -o road.rgrd
one "400 scattered, matern12, 1 draw" -m sm12.grf -R 0/20/0/3 -I 0.05 -n 1 -o road.rgrd
# many data on the lattice over a long road: three lines every 2 m along
# the mile (2412 data); the full O(N n^2) --std sum would be ~6000 s
awk 'BEGIN { print "x,y,z"; for (k = 0; k < 804; k++) { x = 1 + 2 * k
	printf "%.2f,0.8,%.6f\n%.2f,2,%.6f\n%.2f,3.2,%.6f\n", x, 2.1 + 0.02 * sin(x), x, 2.1 - 0.01 * cos(x), x, 2.1 + 0.015 * sin(2 * x) } }' > many.csv
model se many.csv > mse.grf
one "mile 2x5 cm, 2412 data on lattice, --std" -m mse.grf -R 0/1609.344/0/4 -I 0.02/0.05 --std -o road.rgrd
echo "peers on the 400 scattered points (20 x 3 m at 5 cm, 24461 nodes; wall, CPU s)"
if [ $have_sk = 1 ]; then
	peer "sklearn predict mean+std" 24461 $PY "$top/bench/peer_sklearn_sample.py" 401 61 0.05 0.05 $S2 $LX $LY scat.csv $NUG predict
	awk -v n=24461 'BEGIN { printf "%-26s %9d not run: the covariance alone is %.1f GiB\n", "sklearn sample_y", n, 8 * n * n / 2^30 }'
fi
[ $have_rf = 0 ] || peer "RandomFields conditional" 24461 Rscript "$top/bench/peer_r_sample.R" rf 401 61 0.05 0.05 $S2 $LX $LY scat.csv $NUG
[ $have_gs = 0 ] || peer "gstat krigeSimCE cond." 24461 Rscript "$top/bench/peer_r_sample.R" gstat 401 61 0.05 0.05 $S2 $LX $LY scat.csv $NUG
echo "peers with matern32 on the same points (the kernel of sm32.grf)"
if [ $have_sk = 1 ]; then
	peer "sklearn predict mean+std" 24461 env PEER_KERNEL=matern32 $PY "$top/bench/peer_sklearn_sample.py" 401 61 0.05 0.05 $S2 $LX $LY scat.csv $NUG predict
fi
[ $have_rf = 0 ] || peer "RandomFields conditional" 24461 env PEER_KERNEL=matern32 Rscript "$top/bench/peer_r_sample.R" rf 401 61 0.05 0.05 $S2 $LX $LY scat.csv $NUG
