set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/successors-memory.png.tmp'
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
1 7.95703125
2 8.11328125
4 8.41015625
8 8.984375
16 10.0898438
32 12.2773438
64 16.65625
128 25.4648438
EOD
$d1 << EOD
1 10.8710938
2 29.0195312
4 90.3046875
EOD
$d2 << EOD
1 9.36328125
2 9.76953125
4 11.0429688
8 13.625
16 18.6328125
32 28.640625
64 48.640625
128 88.6953125
EOD
$d3 << EOD
1 7.97265625
2 8.12890625
4 8.41796875
8 8.9921875
16 10.1015625
32 12.2890625
64 16.6679688
128 25.4726562
EOD
$d4 << EOD
1 9.1875
2 11.0195312
4 19.2265625
8 50.6445312
16 172.695312
32 617.773438
64 1168.51562
128 1177.30859
EOD
$d5 << EOD
1 15.2382812
2 22.9101562
4 33.9375
8 54.4726562
16 99.515625
32 205.773438
64 355.253906
128 636.964844
EOD
$d6 << EOD
1 21.6523438
2 38.828125
4 67.46875
8 104.121094
16 175.222656
32 328.035156
64 629.285156
EOD
$d7 << EOD
1 8.01171875
2 8.1796875
4 8.48046875
8 9.02734375
16 10.1289062
32 12.296875
64 16.7070312
128 25.5117188
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-vi', $d4 using 1:2 with linespoints pointsize 1.2 title 'exhaustive', $d5 using 1:2 with linespoints pointsize 1.2 title 'augmented', $d6 using 1:2 with linespoints pointsize 1.2 title 'augmented-history', $d7 using 1:2 with linespoints pointsize 1.2 title 'naive'
unset output
