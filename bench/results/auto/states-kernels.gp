set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.states-kernels.png.apsolve-tmp.26368.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'states: AP-PI kernels, single thread'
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
500 1.0557e-05
1000 2.9699e-05
2000 3.7398e-05
4000 8.0853e-05
8000 0.000311299
16000 0.000415333
32000 0.000881965
64000 0.011635501
EOD
$d1 << EOD
500 1.1527e-05
1000 3.3741e-05
2000 4.53245e-05
4000 0.0001440015
8000 0.0003135735
16000 0.0006938055
32000 0.0009483105
64000 0.023259296
EOD
$d2 << EOD
500 3.7616e-05
1000 0.000111104
2000 0.000183277
4000 0.000491809
8000 0.001149632
16000 0.002110296
32000 0.016558467
64000 0.063971176
EOD
$d3 << EOD
500 0.000770408
1000 0.001672928
2000 0.011193223
4000 0.010889975
8000 0.018996336
16000 0.131236095
32000 0.242185618
64000 0.480163425
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
