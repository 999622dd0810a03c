set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.states-time.png.apsolve-tmp.26368.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'states: time to the tolerance (median; skipped points absent)'
set xlabel 'states |S|'
set ylabel 'seconds'
set linetype 1 lc rgb '#1f77b4' lw 2 pt 7
set linetype 2 lc rgb '#d62728' lw 2 pt 5
set linetype 3 lc rgb '#2ca02c' lw 2 pt 9
set linetype 4 lc rgb '#9467bd' lw 2 pt 11
set linetype 5 lc rgb '#ff7f0e' lw 2 pt 13
set linetype 6 lc rgb '#8c564b' lw 2 pt 6
set linetype 7 lc rgb '#e377c2' lw 2 pt 4
set linetype 8 lc rgb '#000000' lw 2 pt 8
$d0 << EOD
500 0.00508188
1000 0.029179278
2000 0.071489881
4000 0.094913008
8000 0.211735416
16000 0.668634868
32000 1.54900568
64000 4.73253541
EOD
$d1 << EOD
500 0.382995677
1000 1.36772767
2000 6.67536938
EOD
$d2 << EOD
500 0.002350324
1000 0.014435675
2000 0.027421189
4000 0.183478826
8000 0.307986308
16000 0.679706928
32000 1.63693166
64000 5.65067239
EOD
$d3 << EOD
500 0.003282069
1000 0.012755359
2000 0.05477769
4000 0.107426207
8000 0.264585195
16000 0.848382616
32000 1.3575543
64000 4.16961225
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
