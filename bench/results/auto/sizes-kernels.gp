set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.sizes-kernels.png.apsolve-tmp.26368.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'sizes: AP-PI kernels, single thread'
set xlabel 'joint actions |A| = n^2 (two factors of n values)'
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
4 2.8139e-05
9 1.9036e-05
16 3.4284e-05
36 2.7026e-05
64 4.0029e-05
144 5.3436e-05
256 8.9556e-05
576 9.3911e-05
1024 0.00012693
EOD
$d1 << EOD
4 2.95325e-05
9 3.0534e-05
16 8.42735e-05
36 0.0001257345
64 0.0012962425
144 0.0007251595
256 0.007950261
576 0.014459467
1024 0.020726333
EOD
$d2 << EOD
4 8.9942e-05
9 0.000120224
16 0.000250225
36 0.000451273
64 0.003289568
144 0.00183852
256 0.012012493
576 0.052978649
1024 0.060066207
EOD
$d3 << EOD
4 0.001154339
9 0.015672154
16 0.01242918
36 0.163337117
64 0.615356
144 2.78368801
256 9.4475884
576 38.8268179
1024 131.608589
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
