set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.states-memory.png.apsolve-tmp.14394.gnuplot'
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
1000 10.1289062
2000 11.0898438
4000 12.7578125
8000 15.7304688
16000 21.65625
32000 33.5078125
64000 57.1953125
EOD
$d1 << EOD
500 15.4453125
1000 31.8085938
2000 84.6054688
EOD
$d2 << EOD
500 10.1171875
1000 11.2070312
2000 12.9921875
4000 16.1835938
8000 22.515625
16000 35.3398438
32000 60.859375
64000 111.226562
EOD
$d3 << EOD
500 9.6796875
1000 10.34375
2000 11.2734375
4000 12.7578125
8000 15.7304688
16000 21.65625
32000 33.5078125
64000 57.1953125
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
