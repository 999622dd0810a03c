set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.sizes-memory.png.apsolve-tmp.14394.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'sizes: peak resident memory of the run (model included)'
set xlabel 'joint actions |A| = n^2 (two factors of n values)'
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
4 10.421875
9 10.8085938
16 11.328125
36 12.7070312
64 14.5625
144 19.7578125
256 26.9140625
576 47.0703125
1024 75.0390625
EOD
$d1 << EOD
4 34.3007812
9 34.828125
16 42.375
36 42.3671875
64 41.2070312
144 45.8515625
256 56.2695312
576 96.0273438
1024 111.734375
EOD
$d2 << EOD
4 11.0703125
9 11.6796875
16 12.5585938
36 14.2265625
64 16.5195312
144 22.5820312
256 30.6054688
576 52.5039062
1024 82.2109375
EOD
$d3 << EOD
4 10.421875
9 10.8164062
16 11.328125
36 12.7070312
64 14.5625
144 19.7578125
256 26.9140625
576 47.0703125
1024 75.0390625
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
