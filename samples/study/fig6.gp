# fig6.gp — ten individual LCA bushing vertical load histories (runs 0-9
# of kernel k), one per posterior road.  Given: k, nshow (<= 10).
load study.'/style.gp'
set title sprintf("Fig. 6 - %s over %d posterior roads of the %s model", load, nshow, kname(k))
set xlabel 'time t (s)'
set ylabel sprintf('LCA bushing vertical load %s (N)', load)

plot for [i = 0:nshow - 1] dir.'/runs/'.k.'/'.i.'.csv' using 1:(column(load)) with lines lw 1 title sprintf('road %d', i)
