set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.successors-memory.png.apsolve-tmp.26368.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'successors: peak resident memory of the run (model included)'
set xlabel 'successors per (s,a) pair'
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
1 10.6054688
2 10.9023438
4 11.3632812
8 12.2851562
16 14.1210938
32 17.78125
64 25.1132812
128 39.7617188
EOD
$d1 << EOD
1 13.1289062
2 39.140625
EOD
$d2 << EOD
1 11.8164062
2 12.2539062
4 13.0820312
8 15.46875
16 20.59375
32 30.6054688
64 50.515625
128 86.6523438
EOD
$d3 << EOD
1 10.6640625
2 10.8984375
4 13.0820312
8 15.46875
16 20.59375
32 30.6054688
64 50.515625
128 39.7617188
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
