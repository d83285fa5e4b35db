# paired.awk — the difference of two runs on the same times, channel by
# channel: awk -F, -f paired.awk a.csv b.csv writes t,<channels> with
# a - b (the runs of two kernels on the same white noise: common random
# numbers).  Both runs must have the same header and times; metadata
# lines are dropped but one saying what the file is.
FNR == 1 { f++ }
/^#/ { next }
f == 1 && !h1 { hdr = $0; h1 = 1; next }
f == 1 { a[++n] = $0; next }
f == 2 && !h2 {
	if ($0 != hdr) { print "paired.awk: " FILENAME ": other channels than the first run" > "/dev/stderr"; exit 1 }
	h2 = 1; print "# content = paired difference, " ARGV[1] " - " ARGV[2]; print hdr; next
}
f == 2 {
	if (++m > n || split(a[m], v, ",") != NF || v[1] != $1) {
		print "paired.awk: " FILENAME ":" FNR ": not the first run's time" > "/dev/stderr"; exit 1 }
	line = $1
	for (i = 2; i <= NF; i++) line = line "," sprintf("%.10g", v[i] - $i)
	print line
}
END { if (m != n) { print "paired.awk: the runs differ in length" > "/dev/stderr"; exit 1 } }
