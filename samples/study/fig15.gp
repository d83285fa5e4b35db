# fig15.gp — the distribution across the runs of the rainflow
# damage-equivalent load range of the LCA bushing (ASTM E1049-85, Basquin
# slope and cycles as the study's RAINFLOW), one empirical CDF per kernel.
load study.'/style.gp'
set title sprintf("Fig. 15 - rainflow damage-equivalent load range of %s across the runs", load)
set xlabel sprintf('damage-equivalent load range %s_del (N)', load)
set ylabel 'fraction of runs (empirical CDF)'

nk = words(kernels)
array n[nk]
do for [i = 1:nk] { stats dir.'/damage-'.word(kernels, i).'.csv' using (column(load.'_del')) nooutput; n[i] = STATS_records }
set yrange [0:1]
plot for [i = 1:nk] dir.'/damage-'.word(kernels, i).'.csv' using (column(load.'_del')):(1.0 / n[i]) smooth cumulative with steps lw 2 \
     title sprintf('%s (%d runs)', kname(word(kernels, i)), n[i])
