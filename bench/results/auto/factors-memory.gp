set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.factors-memory.png.apsolve-tmp.14394.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'factors: peak resident memory of the run (model included)'
set xlabel 'joint actions |A| = 2^K (K binary factors)'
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
2 10.2460938
4 10.3789062
8 10.78125
16 11.2695312
32 12.5546875
64 14.5195312
128 19.0546875
256 26.8710938
EOD
$d1 << EOD
2 33.15625
4 33.8867188
8 42.4335938
16 33.0078125
32 37.9492188
64 40.5664062
128 49.3828125
256 56.9882812
EOD
$d2 << EOD
2 10.8867188
4 11.015625
8 11.8710938
16 12.359375
32 14.515625
64 16.4726562
128 22.7460938
256 30.5625
EOD
$d3 << EOD
2 10.2460938
4 10.3789062
8 10.78125
16 11.2734375
32 12.5585938
64 14.5234375
128 19.0546875
256 26.8710938
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
