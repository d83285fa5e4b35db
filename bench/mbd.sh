#!/bin/sh
# bench/mbd.sh — mbd-run benchmarks (run by bench/run.sh, `make bench`).
#
# 1. Andrews' squeezing mechanism to t = 0.03 s at rtol = atol = 1e-8 (and
#    1e-10), KLU and dense: solver wall time (the run's own, the
#    `wall S s` of mbd-run -v's last line on stderr, best of 5, so
#    process start-up is left out), steps, residual and
#    Jacobian evaluations, error at t = 0.03 against the Test Set for IVP
#    Solvers; beside the peer bench/peer_andrews.py (the test set's
#    7-angle formulation at index 1, scipy solve_ivp DOP853).
# 2. A chain of N links (0.1 m, 0.1 kg) joined by spherical joints,
#    hanging from the ground, released straight 0.3 rad from the
#    vertical and turned out of plane, under gravity for 5 s at rtol 1e-6:
#    KLU against dense for N = 5, 10, 20, 50 (dense N = 50 takes minutes;
#    MBD_BENCH_NMAX caps N).
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
BIN=$(cd "$top" && cd "${RQ_BIN:-bin}" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/roaduq-bench-mbd.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"
NMAX=${MBD_BENCH_NMAX:-50}
REF='15.81077119629904 -15.75637105984298 4.082224013073101e-2 -0.5347301163226948 0.5244099658805304 0.5347301163226948 1.048080741042263'

meta() { sed -n "s/^# $2 = //p" "$1"; }
# wall ERR: the wall time (s) mbd-run -v reported in ERR
wall() { sed -n 's/^mbd-run: done: .*, wall \([0-9.]*\) s$/\1/p' "$1"; }
err() {
	awk -F, -v ref="$REF" '/^#/ { next } !h { h = 1; split(ref, r, " "); next }
	    { last = $0 } END { split(last, v, ","); m = 0
	    for (i = 2; i <= 8; i++) { d = v[i] - r[i - 1]; if (d < 0) d = -d; if (d > m) m = d }
	    printf "%.2g\n", m }' "$1"
}
# best wall time of K runs of mbd-run ARGS..., the last run's file in out.csv
best_of() {
	k=$1; shift
	best=""
	for i in $(seq "$k"); do
		"$BIN/mbd-run" -v "$@" -o out.csv 2> out.err
		w=$(wall out.err)
		if [ -z "$best" ] || awk "BEGIN{exit !($w < $best)}"; then best=$w; fi
	done
	echo "$best"
}

echo "Andrews' squeezing mechanism, t = 0..0.03 s (7 bodies, 180 unknowns)"
printf '%-34s %6s %9s %7s %7s %6s %9s\n' "solver" "rtol" "wall ms" "steps" "res" "jac" "error"
for tol in 1e-8 1e-10; do
	for ls in klu dense; do
		w=$(best_of 5 -m "$top/samples/mechanisms/andrews.ini" --rtol $tol --atol $tol --linsol $ls)
		printf '%-34s %6s %9.1f %7s %7s %6s %9s\n' "mbd-run GGL, $ls" $tol \
		    "$(awk "BEGIN{print $w * 1000}")" "$(meta out.csv steps)" \
		    "$(meta out.csv residual_evals)" "$(meta out.csv jacobian_evals)" "$(err out.csv)"
	done
	w=$(best_of 5 -m "$top/samples/mechanisms/andrews.ini" --rtol $tol --atol $tol --jacobian fd)
	printf '%-34s %6s %9.1f %7s %7s %6s %9s\n' "mbd-run GGL, klu, coloured FD" $tol \
	    "$(awk "BEGIN{print $w * 1000}")" "$(meta out.csv steps)" \
	    "$(meta out.csv residual_evals)+$(meta out.csv fd_residual_evals)" \
	    "$(meta out.csv jacobian_evals)" "$(err out.csv)"
	if /usr/bin/python3 -c 'import scipy' 2> /dev/null; then
		set -- $(/usr/bin/python3 "$top/bench/peer_andrews.py" $tol 5)
		printf '%-34s %6s %9.1f %7s %7s %6s %9s\n' "peer: 7 angles, scipy DOP853" $tol \
		    "$(awk "BEGIN{print $1 * 1000}")" "$2" "$3" "-" "$4"
	else
		echo "peer skipped (python3-scipy not installed)"
	fi
done

chain() {
	n=$1
	printf '[model]\ngravity = 0 0 -9.81\n[solver]\nt_end = 5\ndt_out = 0.01\n'
	printf 'rtol = 1e-6\natol = 1e-8\n[ground]\nmarker.o = 0 0 0\n'
	i=1
	while [ "$i" -le "$n" ]; do
		if [ "$i" -eq 1 ]; then rel=ground.o; rot="orientation = z 0.2 y 1.27"
		else rel=L$((i - 1)).e; rot=""; fi
		printf '[body L%d]\nrelative_to = %s\n%s\nmass = 0.1\n' "$i" "$rel" "$rot"
		printf 'inertia = 1e-5 8.4e-5 8.4e-5\ncm = 0.05 0 0\n'
		printf 'marker.s = 0 0 0\nmarker.e = 0.1 0 0\n'
		printf '[joint J%d]\ntype = spherical\ni = %s\nj = L%d.s\n' "$i" "$rel" "$i"
		i=$((i + 1))
	done
}
echo
echo "Chain of N links with spherical joints, gravity, 5 s, rtol 1e-6"
printf '%4s %7s %7s %10s %10s %8s %8s\n' N unknowns nnz "klu s" "dense s" ratio steps
for n in 5 10 20 50; do
	[ "$n" -le "$NMAX" ] || continue
	chain $n > chain$n.ini
	"$BIN/mbd-run" -v -m chain$n.ini --linsol klu -c energy -o k.csv 2> k.err
	"$BIN/mbd-run" -v -m chain$n.ini --linsol dense -c energy -o d.csv 2> d.err
	wk=$(wall k.err); wd=$(wall d.err)
	printf '%4d %7d %7s %10.3f %10.3f %8.1f %8s\n' $n "$(meta k.csv unknowns)" \
	    "$(meta k.csv jacobian_nnz)" "$wk" "$wd" \
	    "$(awk "BEGIN{print $wd / $wk}")" "$(meta k.csv steps)/$(meta d.csv steps)"
done
