set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/factors-memory.png.tmp'
set logscale xy
set grid
set key top left box opaque
set title 'factors: peak resident memory of the run (model included)'
set xlabel 'joint actions |A| = 2^K (K binary factors)'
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
2 7.33984375
4 7.4453125
8 7.74609375
16 8.25
32 9.3125
64 11.421875
128 15.4179688
256 23.2421875
EOD
$d1 << EOD
2 31.1679688
4 31.8007812
8 62.421875
16 31.6640625
32 37.4453125
64 40.1171875
128 70.0351562
256 78.1367188
EOD
$d2 << EOD
2 8.26953125
4 8.3359375
8 9.40234375
16 9.90625
32 12.2578125
64 14.5039062
128 21
256 28.828125
EOD
$d3 << EOD
2 7.3359375
4 7.45703125
8 7.75390625
16 8.26171875
32 9.32421875
64 11.4335938
128 15.4296875
256 23.2539062
EOD
$d4 << EOD
2 8.125
4 10.46875
8 13.7773438
16 32.9257812
32 58.9101562
64 205.527344
128 401.945312
256 1311.97656
EOD
$d5 << EOD
2 8.875
4 13.2617188
8 25.7851562
16 83.4140625
32 259.277344
EOD
$d6 << EOD
2 9.0703125
4 18.078125
8 45.3398438
16 251.671875
EOD
$d7 << EOD
2 7.35546875
4 7.5
8 7.78515625
16 8.30078125
32 9.5078125
64 11.4375
128 15.4453125
256 23.2617188
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-vi', $d4 using 1:2 with linespoints pointsize 1.2 title 'exhaustive', $d5 using 1:2 with linespoints pointsize 1.2 title 'augmented', $d6 using 1:2 with linespoints pointsize 1.2 title 'augmented-history', $d7 using 1:2 with linespoints pointsize 1.2 title 'naive'
unset output
