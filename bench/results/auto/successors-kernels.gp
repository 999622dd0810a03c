set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.successors-kernels.png.apsolve-tmp.26368.gnuplot'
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
1 2.64e-05
2 2.997e-05
4 3.7583e-05
8 6.7339e-05
16 0.000100616
32 0.000215485
64 0.000479737
128 0.001631426
EOD
$d1 << EOD
1 2.89945e-05
2 3.4922e-05
4 4.53075e-05
8 8.9638e-05
16 0.00013518
32 0.000241388
64 0.00477535
128 0.0056471755
EOD
$d2 << EOD
1 0.000143774
2 0.000153717
4 0.000189089
8 0.000246398
16 0.000387496
32 0.00061737
64 0.002026937
128 0.009354796
EOD
$d3 << EOD
1 0.006563692
2 0.003205161
4 0.003275022
8 0.007380474
16 0.011516107
32 0.012617244
64 0.017262662
128 0.026484455
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
