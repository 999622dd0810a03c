set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.period-memory.png.apsolve-tmp.14394.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'period: peak resident memory of the run (model included)'
set xlabel 'period L = lcm(c)'
set ylabel 'MiB'
set linetype 1 lc rgb '#1f77b4' lw 2 pt 7
set linetype 2 lc rgb '#d62728' lw 2 pt 5
set linetype 3 lc rgb '#2ca02c' lw 2 pt 9
set linetype 4 lc rgb '#9467bd' lw 2 pt 11
set linetype 5 lc rgb '#ff7f0e' lw 2 pt 13
set linetype 6 lc rgb '#8c564b' lw 2 pt 6
set linetype 7 lc rgb '#e377c2' lw 2 pt 4
set linetype 8 lc rgb '#000000' lw 2 pt 8
$d0 << EOD
1 10.578125
2 10.7304688
4 11.3554688
6 11.6875
30 21.0273438
60 39.5859375
EOD
$d1 << EOD
1 15.9921875
2 35.9765625
4 83.0703125
EOD
$d2 << EOD
1 10.7890625
2 11.3710938
4 13.7382812
6 14.9179688
30 50.15625
60 120.46875
EOD
$d3 << EOD
1 10.578125
2 10.7304688
4 11.3554688
6 11.6875
30 21.0273438
60 39.5859375
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
