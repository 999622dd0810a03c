set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/states-kernels.png.tmp'
set logscale xy
set grid
set key top left box opaque
set title 'states: AP-PI kernels, single thread'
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
500 2.4757e-05
1000 2.3354e-05
2000 4.2962e-05
4000 8.3059e-05
8000 0.000200313
16000 0.000683426
32000 0.002174164
64000 0.013852662
EOD
$d1 << EOD
500 1.1577e-05
1000 2.0304e-05
2000 3.91195e-05
4000 7.78335e-05
8000 0.000149421
16000 0.000363314
32000 0.0015779455
64000 0.0071365575
EOD
$d2 << EOD
500 4.1068e-05
1000 8.0162e-05
2000 0.000177088
4000 0.000343296
8000 0.000672194
16000 0.005583329
32000 0.004994264
64000 0.021920549
EOD
$d3 << EOD
500 0.000827692
1000 0.001634735
2000 0.007324957
4000 0.010554598
8000 0.029866283
16000 0.05591468
32000 0.146222835
64000 0.240888978
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
