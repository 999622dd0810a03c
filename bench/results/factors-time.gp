set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/factors-time.png.tmp'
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
2 0.018379471
4 0.016253239
8 0.015358068
16 0.036608857
32 0.070014735
64 0.075560933
128 0.148522569
256 0.374161986
EOD
$d1 << EOD
2 2.34458598
4 2.72536717
8 3.3311035
16 2.90176748
32 3.04344383
64 3.04179382
128 3.18960012
256 3.63540374
EOD
$d2 << EOD
2 0.019282268
4 0.017576398
8 0.030265045
16 0.030875733
32 0.071078647
64 0.128312529
128 0.178753299
256 0.24297861
EOD
$d3 << EOD
2 0.014201287
4 0.026944831
8 0.051092144
16 0.063047281
32 0.114890831
64 0.239518248
128 0.492470859
256 1.00452959
EOD
$d4 << EOD
2 0.025237468
4 0.098232618
8 0.110459373
16 0.37203953
32 0.688025054
64 2.44390756
128 5.79550556
256 21.051878
EOD
$d5 << EOD
2 0.09216859
4 0.135112734
8 0.426411231
16 1.80218482
32 10.8459288
EOD
$d6 << EOD
2 0.107267463
4 0.699032147
8 4.90033293
16 47.9575627
EOD
$d7 << EOD
2 0.016246556
4 0.020833512
8 0.027389069
16 0.029279572
32 0.084661504
64 0.071225608
128 0.1532217
256 0.27789252
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-vi', $d4 using 1:2 with linespoints pointsize 1.2 title 'exhaustive', $d5 using 1:2 with linespoints pointsize 1.2 title 'augmented', $d6 using 1:2 with linespoints pointsize 1.2 title 'augmented-history', $d7 using 1:2 with linespoints pointsize 1.2 title 'naive'
unset output
