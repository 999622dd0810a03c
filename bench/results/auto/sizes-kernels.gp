set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.sizes-kernels.png.apsolve-tmp.14394.gnuplot'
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
4 2.8825e-05
9 3.3965e-05
16 3.6429e-05
36 3.147e-05
64 5.7258e-05
144 6.9792e-05
256 8.5562e-05
576 0.000127782
1024 0.000189288
EOD
$d1 << EOD
4 2.81935e-05
9 5.1107e-05
16 8.23365e-05
36 0.0001203585
64 0.0003304515
144 0.000542384
256 0.0015036665
576 0.003012128
1024 0.0069556175
EOD
$d2 << EOD
4 8.7827e-05
9 0.000151347
16 0.000223494
36 0.000346146
64 0.000810357
144 0.001880056
256 0.003285722
576 0.008301434
1024 0.015447379
EOD
$d3 << EOD
4 0.000839372
9 0.003968748
16 0.012367907
36 0.059006405
64 0.183235347
144 0.93088579
256 2.9450492
576 15.2867983
1024 47.4422491
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
