set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/states-memory.png.tmp'
set logscale xy
set grid
set key top left box opaque
set title 'states: peak resident memory of the run (model included)'
set xlabel 'states |S|'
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
500 6.79296875
1000 7.4453125
2000 7.94140625
4000 8.8984375
8000 10.8085938
16000 14.5390625
32000 22
64000 36.9140625
EOD
$d1 << EOD
500 13.1757812
1000 29.6445312
2000 82.984375
EOD
$d2 << EOD
500 7.7265625
1000 8.61328125
2000 10.2695312
4000 14.1679688
8000 21.3164062
16000 33.1132812
32000 58.140625
64000 111.140625
EOD
$d3 << EOD
500 7.203125
1000 7.453125
2000 7.95703125
4000 8.91015625
8000 10.8203125
16000 14.546875
32000 22.0117188
64000 36.9257812
EOD
$d4 << EOD
500 9.5
1000 12.1914062
2000 18.3789062
4000 30.2304688
8000 54.2148438
16000 100.421875
32000 195.085938
64000 357.394531
EOD
$d5 << EOD
500 12.3632812
1000 17.8125
2000 28.734375
4000 50.5664062
8000 94.171875
16000 181.265625
32000 355.613281
64000 704.308594
EOD
$d6 << EOD
500 20.546875
1000 33.7851562
2000 60.8671875
4000 114.445312
8000 218.382812
16000 382.417969
EOD
$d7 << EOD
500 7.21875
1000 7.484375
2000 8.0234375
4000 9.03515625
8000 11.015625
16000 14.9296875
32000 22.7578125
64000 38.3945312
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-vi', $d4 using 1:2 with linespoints pointsize 1.2 title 'exhaustive', $d5 using 1:2 with linespoints pointsize 1.2 title 'augmented', $d6 using 1:2 with linespoints pointsize 1.2 title 'augmented-history', $d7 using 1:2 with linespoints pointsize 1.2 title 'naive'
unset output
