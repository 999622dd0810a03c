set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.factors-memory.png.apsolve-tmp.26368.gnuplot'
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
2 10.0976562
4 10.2265625
8 10.625
16 11.1210938
32 12.4140625
64 14.3671875
128 18.8867188
256 26.703125
EOD
$d1 << EOD
2 33.03125
4 33.7617188
8 42.3125
16 32.890625
32 37.8984375
64 40.5390625
128 49.4453125
256 57.0546875
EOD
$d2 << EOD
2 10.7617188
4 10.8867188
8 11.7109375
16 12.21875
32 14.3789062
64 16.3320312
128 22.5898438
256 30.40625
EOD
$d3 << EOD
2 10.7617188
4 10.8867188
8 11.7109375
16 12.21875
32 14.3789062
64 16.3320312
128 18.8867188
256 26.703125
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
