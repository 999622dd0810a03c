set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.successors-memory.png.apsolve-tmp.14394.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'successors: peak resident memory of the run (model included)'
set xlabel 'successors per (s,a) pair'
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
1 10.7578125
2 10.9882812
4 11.4648438
8 12.3789062
16 14.21875
32 17.8867188
64 25.21875
128 39.8789062
EOD
$d1 << EOD
1 13.0625
2 30.1875
4 84.7851562
EOD
$d2 << EOD
1 11.8398438
2 12.2890625
4 13.125
8 15.6289062
16 20.5859375
32 30.7890625
64 50.625
128 90.46875
EOD
$d3 << EOD
1 10.7578125
2 10.9882812
4 11.4648438
8 12.3828125
16 14.2226562
32 17.8984375
64 25.21875
128 39.8789062
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
