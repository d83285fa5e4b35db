# fig5.gp — two posterior road surfaces drawn from the same measurements
# (realizations 0 and 1 of kernel k over the measured stretch), with the
# measured points on them.  Given: k, meas (the measurement CSV).
height = 720
load study.'/style.gp'
set multiplot layout 2,1 title sprintf("Fig. 5 - two posterior roads of the %s model given the same measurements", kname(k))
set xlabel 'longitudinal position x (m)'
set ylabel 'lateral y (m)'
set cblabel 'elevation z (m)'
set palette defined (0 '#1a1a4e', 1 '#3b6fb6', 2 '#f0f0e0', 3 '#c8553d', 4 '#5a1e0e')
unset grid
stats dir.'/surface-0.csv' using 1 nooutput
set xrange [STATS_min:STATS_max]
do for [i = 0:1] {
	set title sprintf('realization %d', i)
	plot dir.'/surface-'.i.'.csv' using 1:2:3 with image notitle, \
	     meas using 1:2 with points pt 7 ps 0.35 lc rgb 'black' title 'measured points'
}
unset multiplot
