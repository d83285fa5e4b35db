# width.awk — one row of the density table: awk -F, -v v=VARIANT -v ch=CH
# -f width.awk stats.csv meas.csv writes v,dx,slices,width_p,width_ci,unit:
# the measurement's spacing along x (m) and its number of lateral slices,
# and the mean over the run of the widths of CH's pointwise 2.5-97.5
# percentile band and of its 95% CI of the mean (ens-stats columns).
FNR == 1 { f++ }
/^#/ { next }
f == 1 && !h { for (i = 1; i <= NF; i++) c[$i] = i; h = 1; next }
f == 1 { wp += $c[ch "_p97_5"] - $c[ch "_p2_5"]; wc += $c[ch "_ci_mean_hi"] - $c[ch "_ci_mean_lo"]; n++; next }
f == 2 && $1 == "x" { next }
f == 2 { if (!($1 in xs)) { xs[$1]; nx++ } if (!($2 in ys)) { ys[$2]; ny++ }
	if (nx == 1 || $1 < x0) x0 = $1; if (nx == 1 || $1 > x1) x1 = $1 }
END { printf "%s,%.6g,%d,%.6g,%.6g,%s\n", v, (x1 - x0) / (nx - 1), ny, wp / n, wc / n, (ch ~ /_a[xyz]$/ ? "m/s^2" : "N") }
