set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/successors-kernels.png.tmp'
set logscale xy
set grid
set key top left box opaque
set title 'successors: AP-PI kernels, single thread'
set xlabel 'successors per (s,a) pair'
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
1 2.684e-05
2 3.0508e-05
4 4.1609e-05
8 8.5133e-05
16 0.000143183
32 0.000324431
64 0.000645343
128 0.00192004
EOD
$d1 << EOD
1 2.4096e-05
2 2.80035e-05
4 3.84485e-05
8 8.3369e-05
16 0.0001730005
32 0.0003569275
64 0.000655643
128 0.0015304145
EOD
$d2 << EOD
1 0.000114639
2 0.000147432
4 0.000170456
8 0.000270958
16 0.000422416
32 0.000805619
64 0.001446895
128 0.003266872
EOD
$d3 << EOD
1 0.004637882
2 0.003328401
4 0.011332967
8 0.00338542
16 0.007829051
32 0.008176896
64 0.004771068
128 0.007520111
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
