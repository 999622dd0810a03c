set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/factors-kernels.png.tmp'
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
2 2.7041e-05
4 2.9556e-05
8 3.8954e-05
16 5.2861e-05
32 0.000114599
64 0.000224188
128 0.000361201
256 0.00069095
EOD
$d1 << EOD
2 1.6722e-05
4 2.39305e-05
8 3.932e-05
16 7.4006e-05
32 0.0001484485
64 0.0003300705
128 0.0007083835
256 0.0018044285
EOD
$d2 << EOD
2 4.8814e-05
4 8.4892e-05
8 0.000124167
16 0.000231853
32 0.000480668
64 0.000972327
128 0.001565171
256 0.012258035
EOD
$d3 << EOD
2 0.000159004
4 0.0009265
8 0.008617869
16 0.049782973
32 0.243412129
64 1.21636744
128 5.58560783
256 25.0446001
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
