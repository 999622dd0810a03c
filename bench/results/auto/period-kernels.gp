set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.period-kernels.png.apsolve-tmp.14394.gnuplot'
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
1 8.988e-06
2 2.9106e-05
4 9.0091e-05
6 0.000116691
30 0.000801249
60 0.002739737
EOD
$d1 << EOD
1 3.176e-05
2 4.4635e-05
4 4.988225e-05
6 4.93183333e-05
30 5.03852333e-05
60 4.20823333e-05
EOD
$d2 << EOD
1 4.6648e-05
2 0.000128884
4 0.000313755
6 0.000447208
30 0.002196146
60 0.004076762
EOD
$d3 << EOD
1 0.002250818
2 0.004709042
4 0.009815055
6 0.013638127
30 0.074334308
60 0.147444664
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
