set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/period-time.png.tmp'
set logscale xy
set grid
set key top left box opaque
set title 'period: time to the tolerance (median; skipped points absent)'
set xlabel 'period L = lcm(c)'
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
1 0.005397144
2 0.015250844
4 0.024639325
6 0.013033066
30 0.0460557
60 0.071809355
EOD
$d1 << EOD
1 0.188601549
2 1.15509947
4 14.5607867
EOD
$d2 << EOD
1 0.002367113
2 0.010222896
4 0.04630652
6 0.067689122
30 0.904445321
60 4.69808533
EOD
$d3 << EOD
1 0.013931352
2 0.018413507
4 0.025760277
6 0.024001937
30 0.03127779
60 0.103984449
EOD
$d4 << EOD
1 0.009929024
2 0.136185123
4 6.9728588
EOD
$d5 << EOD
1 0.164221981
2 0.400356862
4 0.614516612
6 1.16198754
30 6.57522756
60 7.82422529
EOD
$d6 << EOD
1 0.146434339
2 4.52471023
EOD
$d7 << EOD
1 0.007745661
2 0.015307843
4 0.020771062
6 0.030080453
30 0.04830033
60 0.076603105
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-vi', $d4 using 1:2 with linespoints pointsize 1.2 title 'exhaustive', $d5 using 1:2 with linespoints pointsize 1.2 title 'augmented', $d6 using 1:2 with linespoints pointsize 1.2 title 'augmented-history', $d7 using 1:2 with linespoints pointsize 1.2 title 'naive'
unset output
