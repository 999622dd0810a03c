set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.factors-time.png.apsolve-tmp.14394.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'factors: time to the tolerance (median; skipped points absent)'
set xlabel 'joint actions |A| = 2^K (K binary factors)'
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
2 0.001821996
4 0.00242513
8 0.005470897
16 0.006241799
32 0.013195577
64 0.012596983
128 0.038947862
256 0.062573842
EOD
$d1 << EOD
2 0.249333533
4 0.340384195
8 0.460151584
16 0.402161496
32 0.468914975
64 0.448961651
128 0.42763969
256 0.633593004
EOD
$d2 << EOD
2 0.004593483
4 0.007523229
8 0.014148545
16 0.015340716
32 0.021970171
64 0.037716004
128 0.057254953
256 0.113422936
EOD
$d3 << EOD
2 0.001785035
4 0.003405038
8 0.005676346
16 0.006396311
32 0.009893976
64 0.017317335
128 0.02841327
256 0.064178545
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
