#!/bin/sh
# numbers.sh OUT LOAD ACCEL KERNELS — every number of the study's report,
# as CSV name,value,unit: the fitted parameters of each kernel (SI and the
# paper's theta), the band widths of LOAD and ACCEL averaged over the run,
# the damage-equivalent loads, the paired SE-OU differences and the
# held-out check of each model against the scan.  Reads the files the
# study wrote in OUT; awk and sed alone.
set -eu
out=$1 load=$2 accel=$3 kernels=$4
echo "name,value,unit"
# key K FILE: the value of '# K = ...' in a grf-model file
key() { sed -n "s/^# $1 = //p" "$2" | head -n 1; }
# colmean FILE EXPR NAME UNIT: the mean over the rows of an awk expression
# of the named columns c["..."] (metadata skipped)
colmean() {
	awk -F, -v name="$3" -v unit="$4" '/^#/ { next }
	    !h { for (i = 1; i <= NF; i++) c[$i] = i; h = 1; next }
	    { s += '"$2"'; n++ }
	    END { printf "%s,%.6g,%s\n", name, s / n, unit }' "$1"
}
# summ FILE METRIC COLUMN NAME UNIT: a column of a metric's row of an
# ens-stats summary table
summ() {
	awk -F, -v m="$2" -v col="$3" -v name="$4" -v unit="$5" '/^#/ { next }
	    !h { for (i = 1; i <= NF; i++) c[$i] = i; h = 1; next }
	    $1 == m { printf "%s,%.6g,%s\n", name, $c[col], unit; found = 1 }
	    END { if (!found) { print "numbers.sh: " FILENAME ": no metric " m > "/dev/stderr"; exit 1 } }' "$1"
}
unit_of() { case $1 in *_az|*_ay|*_ax) echo m/s^2 ;; *) echo N ;; esac; }
for k in $kernels; do
	m=$out/model-$k.grf
	echo "$k.kernel,$(key kernel "$m"),"
	echo "$k.sigma2,$(key sigma2 "$m"),m^2"
	echo "$k.ell_x,$(key ell "$m" | cut -d, -f1),m"
	echo "$k.ell_y,$(key ell "$m" | cut -d, -f2),m"
	echo "$k.nugget,$(key nugget "$m"),m^2"
	th=$(key theta_paper "$m")
	if [ -n "$th" ]; then
		echo "$k.theta_x,$(echo "$th" | cut -d, -f1),$(key theta_paper_units "$m")"
		echo "$k.theta_y,$(echo "$th" | cut -d, -f2),$(key theta_paper_units "$m")"
	fi
	echo "$k.loglik,$(key loglik "$m"),"
	echo "$k.bic,$(key bic "$m"),"
	for ch in $load $accel; do
		u=$(unit_of "$ch")
		colmean "$out/stats-$k.csv" "\$c[\"${ch}_p97_5\"] - \$c[\"${ch}_p2_5\"]" "$k.$ch.width_p" "$u"
		colmean "$out/stats-$k.csv" "\$c[\"${ch}_ci_mean_hi\"] - \$c[\"${ch}_ci_mean_lo\"]" "$k.$ch.width_ci" "$u"
		colmean "$out/stats-$k.csv" "\$c[\"${ch}_pi_hi\"] - \$c[\"${ch}_pi_lo\"]" "$k.$ch.width_pi" "$u"
	done
	# the damage-equivalent load and the weighted RMS across the runs
	# (ens-stats --summary: the distribution of each per-run metric)
	summ "$out/summary-$k.csv" "${load}_del" mean "$k.del_mean" N
	summ "$out/summary-$k.csv" "${load}_del" p2_5 "$k.del_p2_5" N
	summ "$out/summary-$k.csv" "${load}_del" p97_5 "$k.del_p97_5" N
	summ "$out/summary-$k.csv" "${accel}_wrms" mean "$k.wrms_mean" m/s^2
	if [ -f "$out/krige-$k.csv" ]; then
		awk -F, -v k="$k" 'NR > 1 && $6 == 1 { e = $3 - $4; s += e * e; n++; if (e < 0) e = -e; if (e <= 1.959963984540054 * $5) in95++ }
		    END { printf "%s.heldout_rmse,%.6g,m\n%s.heldout_coverage95,%.4f,\n%s.heldout_n,%d,\n", k, sqrt(s / n), k, in95 / n, k, n }' "$out/krige-$k.csv"
	fi
done
# The paired difference SE - OU of the damage-equivalent load, run by run
# (the same road noise): mean, its Student t interval (t the quantile
# ens-stats used for the SE summary, whose n - 1 degrees of freedom are
# the pairs'), and how many runs load more on SE.
if [ -f "$out/stats-diff.csv" ]; then
	t=$(sed -n 's/^# t_quantile = //p' "$out/summary-se.csv")
	nt=$(sed -n 's/^# runs = //p' "$out/summary-se.csv")
	awk -F, -v del="${load}_del" -v t="$t" -v nt="$nt" 'FNR == 1 { f++; h = 0 }
	    /^#/ { next }
	    !h { for (i = 1; i <= NF; i++) c[$i] = i; h = 1; next }
	    f == 1 { a[$1] = $c[del]; next }
	    f == 2 { d = a[$1] - $c[del]; s += d; ss += d * d; n++; if (d > 0) up++ }
	    END {
		if (n != nt) { print "numbers.sh: " n " pairs, but the SE summary has " nt " runs" > "/dev/stderr"; exit 1 }
		m = s / n; sd = sqrt((ss - n * m * m) / (n - 1))
		printf "diff.del_mean,%.6g,N\ndiff.del_sd,%.6g,N\n", m, sd
		printf "diff.del_ci_lo,%.6g,N\ndiff.del_ci_hi,%.6g,N\ndiff.del_se_higher,%d,\ndiff.n,%d,\n", m - t * sd / sqrt(n), m + t * sd / sqrt(n), up, n
	    }' "$out/damage-se.csv" "$out/damage-ou.csv"
	for ch in $load $accel; do
		u=$(unit_of "$ch")
		colmean "$out/stats-diff.csv" "(\$c[\"${ch}_mean\"] < 0 ? -\$c[\"${ch}_mean\"] : \$c[\"${ch}_mean\"])" "diff.$ch.abs_mean" "$u"
		colmean "$out/stats-diff.csv" "\$c[\"${ch}_p97_5\"] - \$c[\"${ch}_p2_5\"]" "diff.$ch.width_p" "$u"
		colmean "$out/stats-diff.csv" "(\$c[\"${ch}_ci_mean_lo\"] > 0 || \$c[\"${ch}_ci_mean_hi\"] < 0)" "diff.$ch.frac_ci_excludes_0" ""
	done
fi
