set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.states-kernels.png.apsolve-tmp.14394.gnuplot'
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
500 1.4377e-05
1000 2.3344e-05
2000 6.0735e-05
4000 0.000138714
8000 0.000167047
16000 0.000572466
32000 0.001348818
64000 0.004383333
EOD
$d1 << EOD
500 1.42125e-05
1000 2.5734e-05
2000 7.4316e-05
4000 0.0001661
8000 0.0002257585
16000 0.0006645355
32000 0.001730783
64000 0.0052438655
EOD
$d2 << EOD
500 4.3122e-05
1000 8.477e-05
2000 0.000244493
4000 0.000598705
8000 0.000951104
16000 0.002181738
32000 0.005322546
64000 0.014995622
EOD
$d3 << EOD
500 0.000858689
1000 0.0016868
2000 0.003578557
4000 0.007921525
8000 0.013556282
16000 0.029731471
32000 0.061674617
64000 0.126167387
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
