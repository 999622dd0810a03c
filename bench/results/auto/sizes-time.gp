set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.sizes-time.png.apsolve-tmp.26368.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'sizes: time to the tolerance (median; skipped points absent)'
set xlabel 'joint actions |A| = n^2 (two factors of n values)'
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
4 0.028491892
9 0.015266051
16 0.01274171
36 0.051094101
64 0.071606027
144 0.18593408
256 0.234297468
576 0.438558499
1024 0.978264775
EOD
$d1 << EOD
4 1.12870421
9 1.23483992
16 1.57216159
36 1.2318892
64 1.44033585
144 2.09245942
256 1.47728872
576 2.00664119
1024 2.8944191
EOD
$d2 << EOD
4 0.013234642
9 0.00971404
16 0.025372909
36 0.062489619
64 0.139698554
144 0.266613383
256 0.394365345
576 0.663834106
1024 1.53166769
EOD
$d3 << EOD
4 0.013732716
9 0.008286285
16 0.033337277
36 0.040488635
64 0.118827343
144 0.134449507
256 0.311087476
576 0.409172971
1024 0.943021827
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
