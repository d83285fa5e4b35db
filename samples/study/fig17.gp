# fig17.gp — the displacement PSD of the posterior roads (the first ten of
# each kernel along both wheel tracks) against the scan's, on the ISO 8608
# road classes: Gd(n) = Gd(n0) (n/n0)^-2, n0 = 0.1 cycles/m, the class
# limits at Gd(n0) = 32e-6 * 4^i m^3 (A/B, B/C, ... G/H).
load study.'/style.gp'
set title "Fig. 17 - displacement PSD of posterior roads and of the scan, with the ISO 8608 classes"
set logscale xy
set format y '%.0e'
set xlabel 'spatial frequency n (cycles/m)'
set ylabel 'displacement PSD Gd(n) (m^3)'
stats dir.'/psd-scan.csv' using 1 nooutput
set xrange [STATS_min:STATS_max]
nk = words(kernels)
iso(n, i) = 32e-6 * 4**i * (n / 0.1)**-2
xl = STATS_min * 1.3
do for [i = 0:7] { set label 10 + i sprintf('%c', 65 + i) at xl, iso(xl, i) / 2 center textcolor rgb '#888888' }
set yrange [1e-10:1]
cols = '#2f6ea8 #c8553d #3a9d5d #8a4fbf'
plot for [i = 0:6] iso(x, i) with lines dt 3 lc rgb '#aaaaaa' notitle, \
     for [i = 1:nk] dir.'/psd-'.word(kernels, i).'.csv' using 1:2 with lines lw 1.5 lc rgb word(cols, i) title sprintf('posterior roads, %s', kname(word(kernels, i))), \
     dir.'/psd-scan.csv' using 1:2 with lines lw 2 lc rgb 'black' title 'the dense scan (on the study lattice)'
