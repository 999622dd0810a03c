set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.states-memory.png.apsolve-tmp.26368.gnuplot'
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
500 8.890625
1000 10.1015625
2000 10.9375
4000 12.6015625
8000 15.5351562
16000 21.390625
32000 33.1210938
64000 56.5625
EOD
$d1 << EOD
500 15.5273438
1000 31.6796875
2000 84.421875
EOD
$d2 << EOD
500 10.109375
1000 11.0625
2000 12.8476562
4000 16.0585938
8000 22.3789062
16000 35.078125
32000 60.4765625
64000 111.089844
EOD
$d3 << EOD
500 10.109375
1000 11.0625
2000 12.8476562
4000 12.6015625
8000 15.5351562
16000 21.390625
32000 33.1210938
64000 56.5625
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
