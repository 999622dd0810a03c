set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.successors-kernels.png.apsolve-tmp.14394.gnuplot'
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
1 3.3132e-05
2 3.4566e-05
4 4.195e-05
8 6.7688e-05
16 0.000138764
32 0.000151808
64 0.000361295
128 0.000674459
EOD
$d1 << EOD
1 3.88335e-05
2 4.0146e-05
4 5.1773e-05
8 9.4664e-05
16 0.000167192
32 0.000258084
64 0.000505088
128 0.001198829
EOD
$d2 << EOD
1 0.000148602
2 0.000144113
4 0.000183077
8 0.000255575
16 0.000388266
32 0.000563318
64 0.001049001
128 0.002584352
EOD
$d3 << EOD
1 0.003567948
2 0.003306522
4 0.003312643
8 0.003667305
16 0.003895079
32 0.003957586
64 0.005164927
128 0.006283618
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
