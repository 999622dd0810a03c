set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.successors-time.png.apsolve-tmp.14394.gnuplot'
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
1 0.011756948
2 0.007950339
4 0.006350986
8 0.008420371
16 0.011232554
32 0.01928137
64 0.034632877
128 0.073009836
EOD
$d1 << EOD
1 0.027124125
2 0.300416209
4 3.09385762
EOD
$d2 << EOD
1 0.033930344
2 0.019762744
4 0.017260188
8 0.02754802
16 0.043962663
32 0.080084383
64 0.153060595
128 1.03115928
EOD
$d3 << EOD
1 0.015970731
2 0.007661411
4 0.006489579
8 0.008209721
16 0.013522568
32 0.018978897
64 0.034505125
128 0.069787073
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
