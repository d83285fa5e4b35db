# fig16.gp — the learned model against the dense scan along a lateral
# line the measurement never saw (y = yline, between the slices): the
# scan, the posterior mean and the 95% predictive band of a measurement
# (mean -+ 1.96 sd, grf-sample --std --with-noise), one panel per kernel,
# with the held-out RMSE and coverage of all unmeasured nodes.
load study.'/style.gp'
if (!exists('yline')) yline = 0.6096
nk = words(kernels)
set terminal pngcairo size 1000,(250 * nk + 60)
set output out
num(name) = system("awk -F, '$1 == \"".name."\" { print $2 }' ".dir."/numbers.csv")
on(y) = abs(y - yline) < 1e-6
set multiplot layout nk,1 title sprintf("Fig. 16 - the learned models against the scan at y = %g m (held out)", yline)
set xlabel 'longitudinal position x (m)'
set ylabel 'elevation z (m)'
set key top left horizontal
do for [i = 1:nk] {
	k = word(kernels, i); f = dir.'/krige-'.k.'.csv'
	set title sprintf('%s: held-out RMSE %s m, coverage of the 95%% predictive band %s (%s nodes)', kname(k), \
	    num(k.'.heldout_rmse'), num(k.'.heldout_coverage95'), num(k.'.heldout_n'))
	plot f using (on($2) ? $1 : 1/0):($4 - 1.959964 * $5):($4 + 1.959964 * $5) with filledcurves fc rgb c_p title '95% predictive band of a measurement', \
	     '' using (on($2) ? $1 : 1/0):4 with lines lw 1.5 lc rgb c_mean title 'posterior mean', \
	     '' using (on($2) ? $1 : 1/0):3 with lines lw 1 lc rgb '#c8553d' title 'scan'
}
unset multiplot
