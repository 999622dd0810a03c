set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.factors-kernels.png.apsolve-tmp.14394.gnuplot'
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
2 2.085e-05
4 2.0689e-05
8 3.9715e-05
16 3.9796e-05
32 5.5254e-05
64 3.7892e-05
128 8.925e-05
256 6.3741e-05
EOD
$d1 << EOD
2 1.5304e-05
4 2.0203e-05
8 4.65935e-05
16 8.4821e-05
32 0.000158015
64 0.000190902
128 0.000626568
256 0.000999265
EOD
$d2 << EOD
2 4.3642e-05
4 6.8019e-05
8 0.000143663
16 0.000247389
32 0.000487464
64 0.00053281
128 0.001526826
256 0.002450297
EOD
$d3 << EOD
2 0.000115199
4 0.000768647
8 0.004781039
16 0.024126399
32 0.121300057
64 0.536959233
128 2.68025903
256 12.1394375
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
