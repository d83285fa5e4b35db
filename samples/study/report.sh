#!/bin/sh
# report.sh OUT — the study's report: one static HTML page on standard
# output, relative links only, every figure with its caption and the
# numbers behind it (OUT/numbers.csv, OUT/rank.csv, the model files) and
# the provenance: program versions, seeds, the commands.  The study's
# settings come in the environment (RUNS SEED KERNELS FIGS LOAD ACCEL MEAS
# GRID CMD_FIT CMD_RUN CMD_REDUCE, set by the study's Makefile).  Nothing
# in it depends on the time, the machine or the scheduler, so the same
# study gives the same bytes.
set -eu
out=$1
num() { awk -F, -v n="$1" '$1 == n { print $2; f = 1 } END { if (!f) print "n/a" }' "$out/numbers.csv"; }
# g4 NAME: the number to 4 significant digits, for the tables
g4() { num "$1" | awk '/^[-+0-9.eE]+$/ { printf "%.4g\n", $1; next } { print }'; }
esc() { sed 's/&/\&amp;/g; s/</\&lt;/g; s/>/\&gt;/g'; }
has() { case " $FIGS " in *" $1 "*) return 0 ;; esac; return 1; }
fig() { # NAME CAPTION
	has "$1" || return 0
	printf '<figure id="%s"><a href="%s.png"><img src="%s.png" alt="%s" width="900"></a>\n<figcaption><b>%s.</b> %s</figcaption></figure>\n' \
	    "$1" "$1" "$1" "$1" "$(echo "$1" | sed 's/fig/Fig. /')" "$2"
}
# band numbers of kernel K, channel CH: "percentile band ..., CI ..., PI ..."
bands() {
	u=N; case $2 in *_a?) u='m/s<sup>2</sup>' ;; esac
	printf 'Mean widths over the run: pointwise 2.5-97.5 percentile band %s %s, 95%% CI of the mean %s %s, 95%% prediction interval %s %s.' \
	    "$(num "$1.$2.width_p")" "$u" "$(num "$1.$2.width_ci")" "$u" "$(num "$1.$2.width_pi")" "$u"
}
kn() { if [ "$1" = best ]; then echo "best ($(num best.kernel))"; else echo "$1"; fi; }
meas=$MEAS; case $meas in "$out"/*) meas=${meas#"$out"/} ;; esac

cat <<EOT
<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>roaduq study: $LOAD over $RUNS posterior roads per kernel</title>
<style>
body { font-family: sans-serif; max-width: 960px; margin: 2em auto; line-height: 1.4; color: #222 }
table { border-collapse: collapse; margin: 0.5em 0 1em } td, th { border: 1px solid #bbb; padding: 2px 8px; text-align: right }
th { background: #eee } td:first-child, th:first-child { text-align: left }
figure { margin: 1.5em 0 } figcaption { font-size: 0.95em } code, pre { background: #f4f4f4 } pre { padding: 0.5em; white-space: pre-wrap }
</style></head><body>
<h1>Vehicle loads on an uncertain road: $(echo "$KERNELS" | sed 's/ /, /g')</h1>
<p>The road models were fitted by maximum likelihood to the measurement <a href="$(echo "$meas" | esc)">$(echo "$meas" | esc)</a>;
$RUNS posterior roads were drawn from each (seed $SEED; realization <i>i</i> of every kernel from the same white noise),
the vehicle was driven over each, and the ensemble reduced by ens-stats.  Bands are named for what they are: the
<i>pointwise 2.5-97.5 percentile band</i> (where the middle 95% of the runs lie at each instant), the <i>95% CI of the
mean</i> (where the ensemble mean is) and the <i>95% prediction interval</i> (where one more run will lie at an instant).</p>

<h2>The road models</h2>
<table><tr><th>kernel</th><th>&sigma;<sup>2</sup> (m<sup>2</sup>)</th><th>&ell;<sub>x</sub> (m)</th><th>&ell;<sub>y</sub> (m)</th><th>nugget (m<sup>2</sup>)</th><th>paper's &theta;<sub>x</sub>, &theta;<sub>y</sub></th><th>log-likelihood</th><th>BIC</th></tr>
EOT
for k in $KERNELS; do
	u=$(awk -F, -v n="$k.theta_x" '$1 == n { print $3 }' "$out/numbers.csv" | sed 's/\^2/<sup>2<\/sup>/')
	th="$(g4 "$k.theta_x"), $(g4 "$k.theta_y") $u"
	[ "$(num "$k.theta_x")" = n/a ] && th='(no &theta; for this kernel)'
	printf '<tr><td><a href="model-%s.grf">%s</a></td><td>%s</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td></tr>\n' \
	    "$k" "$(kn "$k")" "$(g4 "$k.sigma2")" "$(g4 "$k.ell_x")" "$(g4 "$k.ell_y")" "$(g4 "$k.nugget")" "$th" "$(g4 "$k.loglik")" "$(g4 "$k.bic")"
done
echo '</table>'
echo '<p>The paper writes the SE kernel exp(-&Delta;x<sup>2</sup>/&theta;), so &theta; = 2&ell;<sup>2</sup> (m<sup>2</sup>); its OU kernel exp(-|&Delta;x|/&theta;), &theta; = &ell; (m).</p>'
if [ -f "$out/rank.csv" ]; then
	echo '<h3>Which kernel do the data prefer? (grf-fit -k all, ranked by BIC; <a href="rank.csv">rank.csv</a>)</h3>'
	echo '<table><tr><th>rank</th><th>kernel</th><th>log-likelihood</th><th>parameters</th><th>AIC</th><th>BIC</th><th>LOO log predictive</th><th>&Delta;BIC</th></tr>'
	awk -F, 'NR > 1 { printf "<tr>"; for (i = 1; i <= NF; i++) printf "<td>%s</td>", (i >= 3 && i != 4 ? sprintf("%.2f", $i) : $i); print "</tr>" }' "$out/rank.csv"
	echo '</table>'
fi

echo '<h2>The figures</h2>'
fig fig5 "Two posterior roads of the $(kn "$(echo "$KERNELS" | cut -d' ' -f1)") model given the same measurements (black points), realizations 0 and 1 over the measured stretch; elevation in m."
fig fig6 "Individual histories (the first ten runs) of the LCA bushing vertical load $LOAD, one per posterior road of the $(kn "$(echo "$KERNELS" | cut -d' ' -f1)") model (N)."
for k in se ou best; do
	case $k in se) a=fig7 b=fig8 c=fig9 ;; ou) a=fig10 b=fig11 c=fig12 ;; best) a=fig13 b= c= ;; esac
	fig "$a" "$LOAD, $(kn $k) kernel: mean and bands over <a href=\"stats-$k.csv\">stats-$k.csv</a>. $(bands $k "$LOAD") Rainflow damage-equivalent load range (per run <a href=\"damage-$k.csv\">damage-$k.csv</a>, across the runs <a href=\"summary-$k.csv\">summary-$k.csv</a>): mean $(num "$k.del_mean") N, 2.5-97.5 percentiles across the runs $(num "$k.del_p2_5") .. $(num "$k.del_p97_5") N."
	[ -n "$b" ] && fig "$b" "The same as Fig. ${a#fig}, zoomed on the last part of the run."
	[ -n "$c" ] && fig "$c" "CG vertical acceleration $ACCEL, $(kn $k) kernel: mean and bands. $(bands $k "$ACCEL") ISO 2631-1 Wk-weighted r.m.s. acceleration, mean over the runs: $(num "$k.wrms_mean") m/s<sup>2</sup>."
done
fig fig14 "Does the kernel change the load?  SE minus OU, run by run on the same white noise (common random numbers), over <a href=\"stats-diff.csv\">stats-diff.csv</a>.  Damage-equivalent load range, paired difference SE - OU: mean $(num diff.del_mean) N, 95% CI of the mean difference $(num diff.del_ci_lo) .. $(num diff.del_ci_hi) N (Student t, $(num diff.n) pairs; SE higher in $(num diff.del_se_higher) of them).  Load history: mean absolute paired mean difference $(num "diff.$LOAD.abs_mean") N against a pointwise 2.5-97.5 percentile band of the differences $(num "diff.$LOAD.width_p") N wide; the CI of the mean difference excludes 0 at a fraction $(num "diff.$LOAD.frac_ci_excludes_0") of the time steps."
fig fig15 "The distribution across the runs of the rainflow damage-equivalent load range of $LOAD (ASTM E1049-85), one empirical CDF per kernel.$(for k in $KERNELS; do printf ' %s: mean %s N, 2.5-97.5 percentiles %s .. %s N.' "$(kn $k)" "$(num $k.del_mean)" "$(num $k.del_p2_5)" "$(num $k.del_p97_5)"; done)"
fig fig16 "The learned models against the dense scan on the nodes the measurement never saw (held out).$(for k in $KERNELS; do printf ' %s: RMSE %s m, coverage of the 95%% predictive band %s over %s nodes (<a href="krige-%s.csv">krige-%s.csv</a>).' "$(kn $k)" "$(num $k.heldout_rmse)" "$(num $k.heldout_coverage95)" "$(num $k.heldout_n)" "$k" "$k"; done)"
fig fig17 "Displacement PSD (Hann-windowed periodogram, one-sided, m<sup>3</sup>) of the first ten posterior roads of each kernel along both wheel tracks, against the scan's on the same lines, with the ISO 8608 class limits (dotted; classes A-H)."
if [ -f "$out/density.csv" ] && has fig18; then
	fig fig18 "Is the measured grid fine enough? (the paper's section 3.5) The mean width over the run of the pointwise 2.5-97.5 percentile band of $LOAD against the measurement spacing (<a href=\"density.csv\">density.csv</a>)."
	echo '<table><tr><th>measurement</th><th>spacing along x (m)</th><th>slices</th><th>band width (N)</th><th>CI of the mean width (N)</th><th>fitted &ell;<sub>x</sub>, &ell;<sub>y</sub> (m)</th><th>nugget (m<sup>2</sup>)</th></tr>'
	awk -F, 'NR > 1 { print $1, $2, $3, $4, $5 }' "$out/density.csv" | while read -r v dx ns wp wc; do
		m=$(ls "$out/density/$v"/model-*.grf | head -n 1)
		printf '<tr><td>%s</td><td>%s</td><td>%s</td><td>%.1f</td><td>%.1f</td><td>%s</td><td>%.4g</td></tr>\n' "$v" "$dx" "$ns" "$wp" "$wc" \
		    "$(sed -n 's/^# ell = //p' "$m" | awk -F, '{ printf "%.4g, %.4g", $1, $2 }')" "$(sed -n 's/^# nugget = //p' "$m")"
	done
	echo '</table>'
	echo '<p>A measurement much coarser than the road'"'"'s correlation length cannot tell its roughness from measurement noise: the fit puts it into the nugget, the posterior surfaces (drawn without the nugget) come out smooth, and the band shrinks instead of widening.  Read a narrow band from a coarse measurement as a warning, not as certainty.</p>'
fi

cat <<EOT
<h2>Provenance</h2>
<p>Every number above is in <a href="numbers.csv">numbers.csv</a>; the tables of bands and per-run metrics are linked with their figures.</p>
<table><tr><th>program</th><th>version</th></tr>
EOT
for p in road-to-rgr grf-fit grf-sample mbd-run ens-stats; do
	printf '<tr><td>%s</td><td>%s</td></tr>\n' "$p" "$("$p" --version 2>&1 | head -n 1 | esc)"
done
printf '<tr><td>gnuplot</td><td>%s</td></tr>\n' "$(gnuplot --version | esc)"
cat <<EOT
</table>
<p>Seed $SEED (grf-sample; grf-fit's restarts use the same seed); realizations 0 .. $((RUNS - 1)) of each kernel; road grid <code>$(echo "$GRID" | esc)</code>.  The commands (K a kernel, I a realization, J a shard):</p>
<pre>$(printf '%s\n%s\n%s\n' "$CMD_FIT" "$CMD_RUN" "$CMD_REDUCE" | esc)</pre>
</body></html>
EOT
