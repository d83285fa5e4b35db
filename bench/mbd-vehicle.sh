#!/bin/sh
# bench/mbd-vehicle.sh — the full vehicle (run by bench/run.sh, `make bench`).
#
# The paper's manoeuvre: samples/vehicles/hmmwv.ini straight at 10 m/s
# over an 18 m x 2.44 m rough road (bench/mkroad: 901 x 123 nodes at
# 0.02 m, ~3 mm RMS, a wide band of wavelengths and a sub-grid ripple),
# the front axle from mbd-run's default start (3.64 m: the rear tires on
# the road) over 13.7 m (1.37 s) after the 1.5 s settle, every tire on the
# grid throughout.  For the enveloping and the point tire, and for the default
# channels (123 columns every 1 ms) and a single channel: CPU time
# (user + system of the whole process, best of 3), the run's own
# wall_time_s, steps, residual and Jacobian evaluations, and the
# real-time factor (simulated time / CPU time) of the whole run (settle
# included) and of the part after the settle (the settle alone measured
# separately).  Accuracy: the LCA bushing loads against a run at
# tolerances / 100 (RMS of the difference over RMS of the load).  Then a
# perf profile of the default run (where the time goes), when perf is
# installed.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
BIN=$(cd "$top" && cd "${RQ_BIN:-bin}" && pwd)
BENCHBIN=$(cd "$top" && cd "${RQ_BENCH:-build/rel/bench}" && pwd)
V=$top/samples/vehicles/hmmwv.ini
work=$(mktemp -d "${TMPDIR:-/tmp}/roaduq-bench-veh.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"
[ -x "$BENCHBIN/mkroad" ] || { echo "build the bench helpers first (make)"; exit 1; }
"$BENCHBIN/mkroad" 901 123 0.02 0.02 > rough.rgrd

meta() { sed -n "s/^# $2 = //p" "$1"; }
# cpu1 ARGS...: user+system seconds of one run of mbd-run ARGS -o out.csv
# (the child's rusage to the microsecond through Python when it is
# there; /usr/bin/time rounds to 10 ms)
if /usr/bin/python3 -c 'import resource' 2> /dev/null; then
	cpu1() {
		/usr/bin/python3 -c 'import resource, subprocess, sys
subprocess.run(sys.argv[1:], check=True)
r = resource.getrusage(resource.RUSAGE_CHILDREN)
print("%.4f" % (r.ru_utime + r.ru_stime))' "$BIN/mbd-run" "$@" -o out.csv
	}
else
	cpu1() {
		/usr/bin/time -f '%U %S' -o tm.txt "$BIN/mbd-run" "$@" -o out.csv
		awk '{ printf "%.3f", $1 + $2 }' tm.txt
	}
fi
# cpu ARGS...: best of 3 cpu1
cpu() {
	best=""
	for i in 1 2 3; do
		c=$(cpu1 "$@")
		if [ -z "$best" ] || awk "BEGIN{exit !($c < $best)}"; then best=$c; fi
	done
	echo "$best"
}
T=1.37
S=$(sed -n 's/^settle = //p' "$V")
settle_cpu=$(cpu -V "$V" -r rough.rgrd -t 0.001 -c cg_z)
echo "settle alone ($S s simulated): cpu ${settle_cpu} s"
printf '%-11s %-8s %8s %8s %7s %7s %6s %9s %9s\n' tire channels cpu_s wall_s steps res jac rtf_all rtf_run
for tire in enveloping point; do
	for ch in default one; do
		if [ $ch = one ]; then c="-c cg_az"; else c=""; fi
		t=$(cpu -V "$V" -r rough.rgrd --distance 13.7 --set tire.contact=$tire $c)
		printf '%-11s %-8s %8s %8s %7s %7s %6s %9s %9s\n' $tire $ch "$t" \
		    "$(meta out.csv wall_time_s)" "$(meta out.csv steps)" \
		    "$(meta out.csv residual_evals)" "$(meta out.csv jacobian_evals)" \
		    "$(awk -v t="$t" -v T=$T -v S="$S" 'BEGIN { printf "%.2f", (T + S) / t }')" \
		    "$(awk -v t="$t" -v s="$settle_cpu" -v T=$T 'BEGIN { printf "%.2f", T / (t - s) }')"
	done
done
# accuracy of the default tolerances
"$BIN/mbd-run" -V "$V" -r rough.rgrd --distance 13.7 -c '*_lca_*_f?' -o a.csv
"$BIN/mbd-run" -V "$V" -r rough.rgrd --distance 13.7 -c '*_lca_*_f?' \
    --rtol 1e-6 --atol 1e-8 -o b.csv
awk -F, 'FNR == 1 { f++ } /^#/ || /^t,/ { next }
    f == 1 { for (i = 2; i <= NF; i++) a[FNR, i] = $i; n = NF; next }
    { for (i = 2; i <= NF; i++) { d = a[FNR, i] - $i; s[i] += d * d; r[i] += $i * $i } }
    END { m = 0; for (i = 2; i <= n; i++) { q = sqrt(s[i] / r[i]); if (q > m) m = q }
          printf "LCA bushing loads, default tolerances against / 100: %.3g RMS (worst of 24)\n", m }' a.csv b.csv
if command -v perf > /dev/null && perf record -q -o perf.data -g "$BIN/mbd-run" \
    -V "$V" -r rough.rgrd --distance 13.7 -o /dev/null 2> /dev/null; then
	echo "profile (perf, default run, self time >= 2 %):"
	perf report -q -i perf.data --no-children --percent-limit 2 --stdio \
	    --sort dso,symbol 2> /dev/null | grep -E '^ +[0-9.]+%' | head -25
else
	echo "profile: perf not available"
fi
