#!/bin/sh
# bench/mbd-vehicle.sh — the full vehicle (run by bench/run.sh, `make bench`).
#
# samples/vehicles/hmmwv.ini straight at 10 m/s for 13.7 m (1.37 s) over
# three roads, measured as a user runs it: the whole process (start-up,
# road read, the equilibrium and the run, the 123 default channels every
# 1 ms), one core:
#   bench    bench/mkroad: 901 x 123 nodes at 0.02 m, ~3 mm RMS, a wide
#            band of wavelengths and a sub-grid ripple; the front axle
#            from mbd-run's default start (3.64 m: the rear tires on the
#            road), every tire on the grid throughout;
#   belgian  the demo's study road (samples/demo.sh): the real Belgian
#            block (samples/roads/belgian_block.crg) measured on three
#            lines every 5 cm, its SE model by grf-fit, posterior
#            realization 3 (seed 1) by grf-sample on 2.5 cm x 5 cm,
#            ~2.2 cm RMS; the run from x = 726;
#   smooth   a smooth SE posterior, ~2 cm RMS, on 2.54 cm x 5.08 cm (1 x
#            2 in): the SE model with sigma 2 cm and ell 0.5 m x 1 m
#            conditioned on the Belgian block measured every 8 in on three
#            lines 48 in apart (nugget by grf-fit), realization 0 (seed 1);
#            the run from x = 726.
# For each road, the enveloping and the point tire: wall time of the
# process (best of 3), its user + system CPU (rusage, to the
# microsecond), steps, Jacobians, error-test failures, and the real-time
# factor 1.37 s / wall and / CPU.  The machine is shared with other
# work: the CPU column and the instruction counts (callgrind, enveloping
# tire, when valgrind is installed) are the figures to compare.  Then the
# shocks' rates instead of their maps (belgian, smooth: the map's cost),
# the equilibrium by the old 1.5 s settle on the Belgian road, the accuracy
# (LCA bushing loads against a run at tolerances / 100 on the same road,
# RMS of the difference over RMS of the load, worst of 24), and a perf
# profile of the Belgian run (where the time goes) when perf is there.
# The goal is also read over seven posterior roads of the Belgian model
# (realizations 0-6, their median), since one draw's step count moves
# by several per cent with changes at the level of round-off.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
BIN=$(cd "$top" && cd "${RQ_BIN:-bin}" && pwd)
BENCHBIN=$(cd "$top" && cd "${RQ_BENCH:-build/rel/bench}" && pwd)
V=$top/samples/vehicles/hmmwv.ini
work=$(mktemp -d "${TMPDIR:-/tmp}/roaduq-bench-veh.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"
[ -x "$BENCHBIN/mkroad" ] || { echo "build the bench helpers first (make)"; exit 1; }
[ -x /usr/bin/python3 ] || { echo "bench/mbd-vehicle.sh needs python3 (rusage)"; exit 1; }

# --- the roads -------------------------------------------------------------
"$BENCHBIN/mkroad" 901 123 0.02 0.02 > bench.rgrd
"$BIN/road-to-rgr" -o bb.rgrd "$top/samples/roads/belgian_block.crg" 2> /dev/null
"$BIN/road-to-rgr" -R 730/740/-1.2/1.2 -I 0.05/1.2 -f xyz -o m5.csv bb.rgrd
"$BIN/grf-fit" --mean const -o bb.grf m5.csv 2> /dev/null
"$BIN/grf-sample" -m bb.grf -R 722/742/-1.2/1.2 -I 0.025/0.05 --index 3 -s 1 \
    -o belgian.rgrd
"$BIN/road-to-rgr" -R 730/739.9568/-1.2192/1.2192 -I 0.2032/1.2192 -f xyz \
    -o m8.csv bb.rgrd
"$BIN/grf-fit" --mean const --profile no -o fit8.grf m8.csv 2> /dev/null
awk '/^# sigma2 = /{ print "# sigma2 = 0.0004"; next }
     /^# ell = /{ print "# ell = 0.5,1"; next }
     /^# (model_digest|sigma2_se|ell_se|ell_lo|ell_hi|theta_paper|loglik|aic|bic|loo) = /{ next }
     { print }' fit8.grf > smooth.grf
"$BIN/grf-sample" -m smooth.grf -R 721.999/741.9888/-1.2192/1.2192 \
    -I 0.0254/0.0508 -s 1 -o smooth.rgrd
rms() { # ROAD: RMS height along the left wheel track over the run
	"$BIN/road-to-rgr" -f xyz -o - "$1" 2> /dev/null | awk -F, -v x0="$2" '
	    NR > 1 && $1 >= x0 && $1 <= x0 + 13.7 && $2 > 0.85 && $2 < 0.95 {
	    n++; s += $3; q += $3 * $3 } END { printf "%.4f", sqrt(q / n - (s / n) ^ 2) }'
}
echo "roads: bench $(rms bench.rgrd 0) m RMS, belgian $(rms belgian.rgrd 726) m," \
    "smooth $(rms smooth.rgrd 726) m (the left wheel track)"

meta() { sed -n "s/^# $2 = //p" "$1"; }
# run1 ARGS...: "wall cpu" seconds of one whole mbd-run process
run1() {
	/usr/bin/python3 -c 'import resource, subprocess, sys, time
t = time.perf_counter()
subprocess.run(sys.argv[1:], check=True)
w = time.perf_counter() - t
r = resource.getrusage(resource.RUSAGE_CHILDREN)
print("%.4f %.4f" % (w, r.ru_utime + r.ru_stime))' "$BIN/mbd-run" "$@" -o out.csv
}
# best ARGS...: the best of 3 (by wall time)
best() {
	b=""
	for i in 1 2 3; do
		r=$(run1 "$@")
		if [ -z "$b" ] || awk "BEGIN{exit !(${r% *} < ${b% *})}"; then b=$r; fi
	done
	echo "$b"
}
T=1.37
args() { # ROAD: the run's road arguments
	case $1 in
	bench) echo "-r bench.rgrd" ;;
	*) echo "-r $1.rgrd --start 726" ;;
	esac
}
printf '%-8s %-11s %7s %7s %6s %5s %5s %7s %7s\n' road tire wall_s cpu_s steps jac etf rtf_wall rtf_cpu
for road in bench belgian smooth; do
	for tire in enveloping point; do
		r=$(best -V "$V" $(args $road) --distance 13.7 --set tire.contact=$tire)
		printf '%-8s %-11s %7s %7s %6s %5s %5s %7s %7s\n' $road $tire ${r% *} ${r#* } \
		    "$(meta out.csv steps)" "$(meta out.csv jacobian_evals)" \
		    "$(meta out.csv error_test_failures)" \
		    "$(awk -v t=${r% *} -v T=$T 'BEGIN { printf "%.1f", T / t }')" \
		    "$(awk -v t=${r#* } -v T=$T 'BEGIN { printf "%.1f", T / t }')"
	done
done
# the shocks' midstroke rates instead of their maps (hmmwv.ini before
# issue 15: Chrono's HMMWV_ShockForce without its hydraulic bumps, the
# corner rounded by the rates' tanh): what the map costs
awk '/^shock.map.length/ { n++; if (n == 1) print "shock.compression = 12521.5641\nshock.rebound = 22460.0083"
	else print "shock.compression = 14535.5219\nshock.rebound = 35025.354"; next }
    /^shock.map/ { next } { print }' "$V" > rates.ini
for road in belgian smooth; do
	for v in map rates; do
		[ $v = map ] && f=$V || f=rates.ini
		r=$(best -V "$f" $(args $road) --distance 13.7)
		echo "$road, enveloping, shock $v: cpu ${r#* } s, $(meta out.csv steps) steps," \
		    "$(meta out.csv residual_evals) residuals, $(meta out.csv jacobian_evals) Jacobians," \
		    "$(meta out.csv error_test_failures) error-test failures"
	done
done
r=$(best -V "$V" $(args belgian) --distance 13.7 --set run.equilibrium=settle)
echo "belgian, the 1.5 s settle instead of the statics: wall ${r% *} s, cpu ${r#* } s," \
    "$(meta out.csv steps) steps, $(meta out.csv jacobian_evals) Jacobians," \
    "$(meta out.csv error_test_failures) error-test failures"
r=$(best -V "$V" $(args belgian) -t 0.001)
echo "belgian, start-up + statics + 1 ms: wall ${r% *} s, cpu ${r#* } s" \
    "($(meta out.csv statics_iterations) Newton iterations)"
# the goal over the Belgian model's other posterior roads, not one draw:
# realizations 0-6 (the bench's is 3), enveloping tire, best of 3 each
rtfs=""
for k in 0 1 2 3 4 5 6; do
	"$BIN/grf-sample" -m bb.grf -R 722/742/-1.2/1.2 -I 0.025/0.05 --index $k \
	    -s 1 -o post.rgrd
	r=$(best -V "$V" -r post.rgrd --start 726 --distance 13.7)
	rtfs="$rtfs $(awk -v t=${r% *} -v T=$T 'BEGIN { printf "%.2f", T / t }')"
done
echo "belgian posterior roads 0-6, enveloping, RTF (wall):$rtfs;" \
    "median $(echo $rtfs | tr ' ' '\n' | sort -n | sed -n 4p)"

# --- accuracy ---------------------------------------------------------------
for road in bench belgian smooth rates:belgian rates:smooth; do
	f=$V
	case $road in rates:*) f=rates.ini road=${road#rates:} ;; esac
	"$BIN/mbd-run" -V "$f" $(args $road) --distance 13.7 -c '*_lca_*_f?' -o a.csv
	"$BIN/mbd-run" -V "$f" $(args $road) --distance 13.7 -c '*_lca_*_f?' \
	    --rtol 1e-6 --atol 1e-8 -o b.csv
	[ "$f" = "$V" ] || road="$road (shock rates)"
	grep -v '^#' a.csv > a.txt
	grep -v '^#' b.csv > b.txt
	awk -F, -v road="$road" 'FNR == 1 { f++; next }
	    f == 1 { for (i = 2; i <= NF; i++) a[FNR, i] = $i; n = NF; next }
	    { for (i = 2; i <= NF; i++) { d = a[FNR, i] - $i; s[i] += d * d; r[i] += $i * $i } }
	    END { m = 0; for (i = 2; i <= n; i++) { q = sqrt(s[i] / r[i]); if (q > m) m = q }
	          printf "%s: LCA bushing loads against tolerances / 100: %.3g%% RMS (worst of 24)\n", road, 100 * m }' a.txt b.txt
done

# --- instructions and profile -------------------------------------------------
if command -v valgrind > /dev/null; then
	for road in bench belgian smooth rates:belgian rates:smooth; do
		f=$V
		case $road in rates:*) f=rates.ini road=${road#rates:} ;; esac
		valgrind --tool=callgrind --callgrind-out-file=cg.out "$BIN/mbd-run" \
		    -V "$f" $(args $road) --distance 13.7 -o /dev/null 2> cg.log
		[ "$f" = "$V" ] || road="$road (shock rates)"
		echo "$road: $(sed -n 's/.*Collected : //p' cg.log) instructions (callgrind, whole process)"
	done
fi
if command -v perf > /dev/null && perf record -q -o perf.data -g "$BIN/mbd-run" \
    -V "$V" $(args belgian) --distance 13.7 -o /dev/null 2> /dev/null; then
	echo "profile (perf, belgian road, enveloping, self time >= 2 %):"
	perf report -q -i perf.data --no-children --percent-limit 2 --stdio \
	    --sort dso,symbol 2> /dev/null | grep -E '^ +[0-9.]+%' | head -25
else
	echo "profile: perf not available"
fi
