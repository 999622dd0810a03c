set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.factors-kernels.png.apsolve-tmp.26368.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'factors: AP-PI kernels, single thread'
set xlabel 'joint actions |A| = 2^K (K binary factors)'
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
2 1.611e-05
4 1.6118e-05
8 3.1417e-05
16 2.3041e-05
32 4.4003e-05
64 3.2485e-05
128 6.4318e-05
256 6.4939e-05
EOD
$d1 << EOD
2 1.14295e-05
4 1.6974e-05
8 2.79845e-05
16 5.8692e-05
32 0.0001469095
64 0.000261918
128 0.000634681
256 0.002978754
EOD
$d2 << EOD
2 3.4785e-05
4 6.9084e-05
8 0.000108603
16 0.000194615
32 0.000428844
64 0.000680046
128 0.001304693
256 0.010994813
EOD
$d3 << EOD
2 0.00011101
4 0.000731263
8 0.012522891
16 0.026215379
32 0.403033017
64 1.88787644
128 8.94105835
256 34.7162403
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
