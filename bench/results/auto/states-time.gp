set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.states-time.png.apsolve-tmp.14394.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'states: time to the tolerance (median; skipped points absent)'
set xlabel 'states |S|'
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
500 0.001728127
1000 0.003137923
2000 0.008104301
4000 0.018530336
8000 0.032463172
16000 0.082072935
32000 0.177628893
64000 0.381668948
EOD
$d1 << EOD
500 0.204498024
1000 0.74608765
2000 3.49735392
EOD
$d2 << EOD
500 0.004759758
1000 0.010767903
2000 0.022288082
4000 0.045575401
8000 0.07981893
16000 0.207462949
32000 0.572385875
64000 1.88305407
EOD
$d3 << EOD
500 0.001715904
1000 0.004142407
2000 0.008378682
4000 0.014839255
8000 0.029169054
16000 0.07985042
32000 0.171349974
64000 0.334865318
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
