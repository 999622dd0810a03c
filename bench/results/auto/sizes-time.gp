set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.sizes-time.png.apsolve-tmp.14394.gnuplot'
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
4 0.002709519
9 0.004657033
16 0.006458841
36 0.011143996
64 0.015659451
144 0.028971549
256 0.057592825
576 0.102127071
1024 0.188418818
EOD
$d1 << EOD
4 0.358620423
9 0.47627788
16 0.509622514
36 0.512302788
64 0.54262599
144 0.556956922
256 0.630776202
576 0.893433025
1024 0.853277052
EOD
$d2 << EOD
4 0.007788102
9 0.012084741
16 0.01487878
36 0.023321142
64 0.035690242
144 0.060898785
256 0.193790505
576 0.229570109
1024 0.256995746
EOD
$d3 << EOD
4 0.003394579
9 0.004609623
16 0.005709549
36 0.011063644
64 0.016003442
144 0.032832443
256 0.113771076
576 0.142733979
1024 0.183909745
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
