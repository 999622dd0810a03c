set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/successors-time.png.tmp'
set logscale xy
set grid
set key top left box opaque
set title 'successors: time to the tolerance (median; skipped points absent)'
set xlabel 'successors per (s,a) pair'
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
1 0.013464019
2 0.026155672
4 0.028545498
8 0.022081777
16 0.081457361
32 0.112983416
64 0.235295508
128 0.683426957
EOD
$d1 << EOD
1 0.075472955
2 1.07329344
4 10.5116099
EOD
$d2 << EOD
1 0.070662553
2 0.041553137
4 0.049942177
8 0.058067214
16 0.086033676
32 0.137064885
64 0.245018138
128 0.547142654
EOD
$d3 << EOD
1 0.030772115
2 0.029504522
4 0.046298545
8 0.043891945
16 0.085912004
32 0.156671873
64 0.338531638
128 0.972705353
EOD
$d4 << EOD
1 0.025180779
2 0.080477718
4 0.178556913
8 0.451916261
16 1.85484536
32 6.93209637
64 13.938306
128 21.6291613
EOD
$d5 << EOD
1 0.128718305
2 0.30556534
4 0.449002572
8 0.674382422
16 2.06125953
32 3.34216624
64 7.91949893
128 14.727169
EOD
$d6 << EOD
1 0.444675925
2 1.38877919
4 2.98771375
8 6.95057081
16 15.2178909
32 24.289529
64 31.3623011
EOD
$d7 << EOD
1 0.027505071
2 0.032626278
4 0.029735915
8 0.045137505
16 0.096160468
32 0.154167727
64 0.328116666
128 0.869641884
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-vi', $d4 using 1:2 with linespoints pointsize 1.2 title 'exhaustive', $d5 using 1:2 with linespoints pointsize 1.2 title 'augmented', $d6 using 1:2 with linespoints pointsize 1.2 title 'augmented-history', $d7 using 1:2 with linespoints pointsize 1.2 title 'naive'
unset output
