set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/period-memory.png.tmp'
set logscale xy
set grid
set key top left box opaque
set title 'period: peak resident memory of the run (model included)'
set xlabel 'period L = lcm(c)'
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
1 7.94140625
2 7.9609375
4 8.0859375
6 8.125
30 9.49609375
60 12.2382812
EOD
$d1 << EOD
1 17.8125
2 33.8632812
4 108.578125
EOD
$d2 << EOD
1 8.26171875
2 8.94921875
4 11.2773438
6 13.0507812
30 54.8164062
60 135.265625
EOD
$d3 << EOD
1 7.96875
2 7.96484375
4 8.08203125
6 8.12109375
30 9.49609375
60 12.2382812
EOD
$d4 << EOD
1 8.75390625
2 20.3164062
4 714.394531
EOD
$d5 << EOD
1 23
2 32.8789062
4 38.4453125
6 52.5195312
30 154.027344
60 206.433594
EOD
$d6 << EOD
1 15.3828125
2 76.4257812
EOD
$d7 << EOD
1 7.96484375
2 8.01171875
4 8.109375
6 8.1484375
30 9.53515625
60 12.2539062
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-vi', $d4 using 1:2 with linespoints pointsize 1.2 title 'exhaustive', $d5 using 1:2 with linespoints pointsize 1.2 title 'augmented', $d6 using 1:2 with linespoints pointsize 1.2 title 'augmented-history', $d7 using 1:2 with linespoints pointsize 1.2 title 'naive'
unset output
