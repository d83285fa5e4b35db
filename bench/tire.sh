#!/bin/sh
# bench/tire.sh — cost of one tire_eval (lib/tire) for the point and the
# enveloping contact on a bilinear and a bicubic road, and of one bicubic
# road_eval (run by bench/run.sh, `make bench BENCH=tire`).  The vehicle
# evaluates four tires several times per integration step (residuals and
# finite-difference Jacobian columns), so these figures bound the tire's
# share of the real-time factor.  Best of 3 runs of 400 000 calls each.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
B=$(cd "$top" && cd "${RQ_BENCH:-build/rel/bench}" && pwd)
n=${TIRE_BENCH_CALLS:-400000}
for r in 1 2 3; do "$B/tire_eval" "$n"; done |
awk '{ k = $1 " " $2; v = $3 + 0; if (!(k in best) || v < best[k]) best[k] = v
       if (!(k in order)) { order[k] = ++m; name[m] = k } }
     END { for (i = 1; i <= m; i++) printf "%-22s %8.1f ns per call\n", name[i], best[name[i]] }'
# cheaper enveloping plans (nrib x npt), bicubic road
for plan in "3 11" "1 15"; do
	set -- $plan
	for r in 1 2 3; do "$B/tire_eval" "$n" "$1" "$2"; done |
	awk -v pl="$1x$2" '$1 == "bicubic" && $2 == "enveloping" { v = $3 + 0
	    if (!b || v < b) b = v } END { printf "bicubic enveloping %-5s %6.1f ns per call\n", pl, b }'
done
