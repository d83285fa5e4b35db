# style.gp — the study figures' common settings (loaded by each figure).
# Variables given on the command line: dir (the study's OUT), out (the PNG);
# set before loading it: height (pixels; default 600).
if (!exists("height")) height = 600
set terminal pngcairo size 1000,height noenhanced font "DejaVu Sans,11" linewidth 1.2
set output out
set datafile separator ','
set datafile commentschars '#'
set grid lc rgb '#dddddd'
set key below box lc rgb "#bbbbbb" height 1.5
set border lw 1
# the band colours, from the widest band to the narrowest
c_pi = '#d6e4f0'; c_p = '#8fb4d9'; c_ci = '#2f6ea8'; c_mean = '#0b2545'
# unit(ch): the SI unit of a channel by its name (roaduq-csv(5))
unit(ch) = (strstrt(ch, '_a') > 0 ? 'm/s^2' : 'N')
# kname(k): the kernel a study's model file holds (best: the data's choice)
kname(k) = k eq 'best' ? 'best = '.system("sed -n 's/^# kernel = //p' ".dir."/model-best.grf") : k
nruns(k) = system("sed -n 's/^# runs = //p' ".dir."/stats-".k.".csv | head -n 1") + 0
