# fig18.gp — is the measured grid fine enough?  The mean width over the
# run of the pointwise 2.5-97.5 percentile band of the LCA load against
# the measurement's spacing along x (3 slices), and with 2 slices instead
# of 3, with the 95% CI of the mean's width as a bar (density.csv).
load study.'/style.gp'
f = dir.'/density.csv'
set title sprintf("Fig. 18 - the band of %s against the measurement spacing", load)
set xlabel 'measurement spacing along x (m)'
set ylabel sprintf('mean width over the run (%s)', unit(load))
set logscale x 2
set offsets graph 0.1, graph 0.1, graph 0.1, graph 0.1
plot f using ($3 == 3 ? $2 : 1/0):4 with linespoints pt 7 lw 1.5 lc rgb c_ci title 'pointwise 2.5-97.5 percentile band, 3 slices 1.2192 m apart', \
     f using ($3 == 2 ? $2 : 1/0):4 with points pt 5 ps 1.5 lc rgb '#c8553d' title 'pointwise 2.5-97.5 percentile band, 2 slices 2.4384 m apart', \
     f using ($3 == 3 ? $2 : 1/0):5 with linespoints pt 6 dt 2 lc rgb c_ci title '95% CI of the mean, 3 slices', \
     f using ($3 == 2 ? $2 : 1/0):5 with points pt 4 ps 1.5 lc rgb '#c8553d' title '95% CI of the mean, 2 slices'
