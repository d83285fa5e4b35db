#!/bin/sh
# progress.sh TOTAL DIR... — the study's progress line on stderr, every
# second until killed: runs done (the .csv files in the DIRs) of TOTAL,
# elapsed time and the ETA from the rate since the start (runs found at
# the start, from an earlier attempt, do not count towards the rate).
total=$1; shift
count() { for d in "$@"; do ls "$d" 2>/dev/null; done | grep -c '\.csv$'; }
t0=$(date +%s); done0=$(count "$@"); last=
mmss() { printf '%d:%02d' $(($1 / 60)) $(($1 % 60)); }
show() {
	n=$(count "$@"); el=$(($(date +%s) - t0)); eta=--:--
	[ "$n" -gt "$done0" ] && eta=$(mmss $(( el * (total - n) / (n - done0) )))
	line="study: $n/$total runs, $(mmss $el) elapsed, ETA $eta"
	# on a terminal the line is redrawn every second, elsewhere written
	# when the count changes
	if [ -t 2 ]; then printf '\r%s ' "$line" >&2
	elif [ "$n" != "$last" ]; then printf '%s\n' "$line" >&2; fi
	last=$n
}
trap 'show "$@"; [ -t 2 ] && printf "\n" >&2; exit 0' TERM INT
while :; do show "$@"; sleep 1; done
