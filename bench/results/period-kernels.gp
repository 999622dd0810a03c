set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/period-kernels.png.tmp'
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
1 9.458e-06
2 2.1592e-05
4 5.3563e-05
6 7.8659e-05
30 0.000621007
60 0.002092528
EOD
$d1 << EOD
1 2.3314e-05
2 2.5008e-05
4 2.46895e-05
6 2.49811667e-05
30 3.38099667e-05
60 3.64964e-05
EOD
$d2 << EOD
1 4.0767e-05
2 9.6114e-05
4 0.000212126
6 0.000327095
30 0.001745896
60 0.011244056
EOD
$d3 << EOD
1 0.002182791
2 0.015632422
4 0.020385325
6 0.032886675
30 0.10362343
60 0.214439033
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
