# band.gp — figs 7-13: the mean of a channel over the runs of one kernel
# and its three bands, each named for what it is (ens-stats(1)): the
# prediction interval for one more run, the pointwise 2.5-97.5 percentile
# band and the confidence interval of the mean.  Given: ch (channel),
# k (kernel), zoom (s; > 0: only the last zoom seconds of the run), fig
# (its number).
load study.'/style.gp'
f = dir.'/stats-'.k.'.csv'
stats f using 1 nooutput
if (zoom > 0 && zoom < STATS_max - STATS_min) { set xrange [STATS_max - zoom:STATS_max] } else { set xrange [STATS_min:STATS_max] }
what = (ch eq accel ? 'CG vertical acceleration '.ch : 'LCA bushing vertical load '.ch)
set title sprintf("Fig. %s - %s, %s kernel: %d posterior roads%s", fig, what, kname(k), nruns(k), zoom > 0 ? sprintf(", the last %g s", zoom) : '')
set xlabel 'time t (s)'
set ylabel sprintf('%s (%s)', ch, unit(ch))

plot f using 1:(column(ch.'_pi_lo')):(column(ch.'_pi_hi')) with filledcurves fc rgb c_pi title '95% prediction interval for one more run (Student t)', \
     '' using 1:(column(ch.'_p2_5')):(column(ch.'_p97_5')) with filledcurves fs transparent solid 0.75 fc rgb c_p title 'pointwise 2.5-97.5 percentile band', \
     '' using 1:(column(ch.'_ci_mean_lo')):(column(ch.'_ci_mean_hi')) with filledcurves fs transparent solid 0.6 fc rgb c_ci title '95% CI of the mean (Student t)', \
     '' using 1:(column(ch.'_mean')) with lines lw 1.5 lc rgb c_mean title 'mean'
