set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.sizes-memory.png.apsolve-tmp.26368.gnuplot'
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
4 10.2695312
9 10.6679688
16 11.171875
36 12.5507812
64 14.4179688
144 19.609375
256 26.7539062
576 46.9179688
1024 74.8828125
EOD
$d1 << EOD
4 34.140625
9 34.78125
16 42.9335938
36 43.2773438
64 42.2382812
144 46.6523438
256 56.3125
576 96
1024 111.941406
EOD
$d2 << EOD
4 10.9140625
9 11.5273438
16 12.2617188
36 14.0742188
64 16.3789062
144 22.4414062
256 30.4375
576 52.359375
1024 82.0703125
EOD
$d3 << EOD
4 10.9140625
9 11.5273438
16 12.2617188
36 14.0742188
64 16.3789062
144 19.609375
256 26.7617188
576 46.9179688
1024 74.8828125
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
