set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.period-kernels.png.apsolve-tmp.26368.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'period: AP-PI kernels, single thread'
set xlabel 'period L = lcm(c)'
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
1 6.277e-06
2 2.7523e-05
4 4.8407e-05
6 7.181e-05
30 0.001051631
60 0.006909
EOD
$d1 << EOD
1 2.5468e-05
2 5.7046e-05
4 2.8961e-05
6 2.86185e-05
30 5.2356e-05
60 8.93270333e-05
EOD
$d2 << EOD
1 4.5007e-05
2 0.000150257
4 0.000228219
6 0.000354361
30 0.005837677
60 0.013156375
EOD
$d3 << EOD
1 0.008387206
2 0.01590599
4 0.01225171
6 0.05079822
30 0.215579815
60 0.41609929
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
