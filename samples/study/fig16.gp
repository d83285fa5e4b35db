# fig16.gp — the learned model against the dense scan along a lateral
# line the measurement never saw (y = yline, between the slices): the
# scan, the posterior mean and the 95% predictive band of a measurement
# (mean -+ 1.96 sd, grf-sample --std --with-noise), one panel per kernel,
# with the held-out RMSE and coverage of all unmeasured nodes.
nk = words(kernels)
height = 340 * nk + 80
load study.'/style.gp'
if (!exists('yline')) yline = 0.6096
num(name) = system("awk -F, '$1 == \"".name."\" { print $2 }' ".dir."/numbers.csv")
set multiplot layout nk,1 title sprintf("Fig. 16 - the learned models against the scan at y = %g m (held out)", yline)
set xlabel 'longitudinal position x (m)'
set key below horizontal maxrows 1 nobox
set ylabel 'elevation z (m)'

do for [i = 1:nk] {
	k = word(kernels, i)
	f = sprintf("< awk -F, 'NR == 1 || ($2 - %.10g)^2 < 1e-12' %s/krige-%s.csv", yline, dir, k)
	set title sprintf('%s: held-out RMSE %s m, coverage of the 95%% predictive band %s (%s nodes)', kname(k), \
	    num(k.'.heldout_rmse'), num(k.'.heldout_coverage95'), num(k.'.heldout_n'))
	plot f using 1:($4 - 1.959964 * $5):($4 + 1.959964 * $5) with filledcurves fc rgb c_p title '95% predictive band of a measurement', \
	     '' using 1:4 with lines lw 1.5 lc rgb c_mean title 'posterior mean', \
	     '' using 1:3 with lines lw 1 lc rgb '#c8553d' title 'scan'
}
unset multiplot
