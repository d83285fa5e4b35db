# krige.awk — the learned model against the dense scan, node by node:
# awk -F, -f krige.awk meas.csv post.csv scan.csv writes
# x,y,scan,mean,sd,heldout in the scan's order: the scan's elevation, the
# posterior mean and the predictive standard deviation of a measurement
# (post.csv: x,y,z,std of grf-sample --mean --std --with-noise) at each
# node of the lattice (m), and
# heldout = 1 where no measurement lies (within 1e-6 m): the nodes the
# model never saw.  Nodes the scan lacks (missing) are left out.
function key(x, y) { return sprintf("%.6f,%.6f", x, y) }
FNR == 1 { f++ }
/^#/ || $1 == "x" { next }
f == 1 { seen[key($1, $2)] = 1; next }
f == 2 { mean[key($1, $2)] = $3; sd[key($1, $2)] = $4; next }
f == 3 && !hdr { print "x,y,scan,mean,sd,heldout"; hdr = 1 }
f == 3 {
	k = key($1, $2)
	if (!(k in mean) || !(k in sd)) {
		print "krige.awk: " FILENAME ":" FNR ": no posterior at " k > "/dev/stderr"; bad = 1; exit 1 }
	print $1 "," $2 "," $3 "," mean[k] "," sd[k] "," (k in seen ? 0 : 1)
}
END { if (!bad && !hdr) { print "krige.awk: no scan nodes" > "/dev/stderr"; exit 1 } }
