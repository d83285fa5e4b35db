# fig14.gp — the SE-OU difference of the LCA load run by run, paired by
# common random numbers (realization i of both kernels from the same white
# noise): its mean over the pairs, the pointwise 2.5-97.5 percentile band
# of the paired differences and the CI of the mean difference.  The
# caption's number: the paired difference of the damage-equivalent load.
load study.'/style.gp'
f = dir.'/stats-diff.csv'
num(name) = system("awk -F, '$1 == \"".name."\" { print $2 }' ".dir."/numbers.csv")
stats f using 1 nooutput
set xrange [STATS_min:STATS_max]
set title sprintf("Fig. 14 - SE minus OU, run by run on the same road noise: %s\ndamage-equivalent load range difference %.0f N (95%% CI of the mean difference %.0f .. %.0f N, %d pairs)", \
    load, num('diff.del_mean') + 0, num('diff.del_ci_lo') + 0, num('diff.del_ci_hi') + 0, num('diff.n') + 0)
set xlabel 'time t (s)'
set ylabel sprintf('paired difference of %s, SE - OU (N)', load)

plot f using 1:(column(load.'_p2_5')):(column(load.'_p97_5')) with filledcurves fs transparent solid 0.75 fc rgb c_p title 'pointwise 2.5-97.5 percentile band of the paired differences', \
     '' using 1:(column(load.'_ci_mean_lo')):(column(load.'_ci_mean_hi')) with filledcurves fs transparent solid 0.6 fc rgb c_ci title '95% CI of the mean difference (Student t)', \
     '' using 1:(column(load.'_mean')) with lines lw 1.5 lc rgb c_mean title 'mean difference', \
     0 with lines lc rgb 'black' dt 2 notitle
