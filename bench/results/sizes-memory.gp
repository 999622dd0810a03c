set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/sizes-memory.png.tmp'
set logscale xy
set grid
set key top left box opaque
set title 'sizes: peak resident memory of the run (model included)'
set xlabel 'joint actions |A| = n^2 (two factors of n values)'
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
4 7.68359375
9 8.0078125
16 8.453125
36 9.734375
64 11.46875
144 16.4023438
256 23.2851562
576 42.9140625
1024 70.3476562
EOD
$d1 << EOD
4 32.1484375
9 32.828125
16 61.6015625
36 41.5898438
64 40.71875
144 45.6523438
256 56.078125
576 101.714844
1024 148.71875
EOD
$d2 << EOD
4 8.52734375
9 9.26171875
16 10.1054688
36 12.046875
64 14.546875
144 20.6640625
256 28.875
576 51.1328125
1024 81.1875
EOD
$d3 << EOD
4 7.69140625
9 8.0234375
16 8.45703125
36 9.7421875
64 11.4804688
144 16.4101562
256 23.2929688
576 42.921875
1024 70.359375
EOD
$d4 << EOD
4 10.7304688
9 19.3671875
16 33.3398438
36 98.9960938
64 209.492188
144 729.980469
256 1312.05859
EOD
$d5 << EOD
4 14.078125
9 36.6992188
16 83.6328125
36 358.859375
64 1003.49609
EOD
$d6 << EOD
4 18.2148438
9 75.7578125
16 252.707031
EOD
$d7 << EOD
4 7.71875
9 8.0390625
16 8.49609375
36 9.7578125
64 11.4765625
144 16.4179688
256 23.3046875
576 42.921875
1024 70.3515625
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-vi', $d4 using 1:2 with linespoints pointsize 1.2 title 'exhaustive', $d5 using 1:2 with linespoints pointsize 1.2 title 'augmented', $d6 using 1:2 with linespoints pointsize 1.2 title 'augmented-history', $d7 using 1:2 with linespoints pointsize 1.2 title 'naive'
unset output
