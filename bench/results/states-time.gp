set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/states-time.png.tmp'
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
500 0.008029304
1000 0.01064445
2000 0.027866461
4000 0.042082417
8000 0.106609626
16000 0.252121212
32000 1.18082267
64000 2.57408178
EOD
$d1 << EOD
500 0.461898546
1000 2.16771135
2000 12.5251264
EOD
$d2 << EOD
500 0.01153381
1000 0.013133488
2000 0.031164324
4000 0.064025149
8000 0.139942043
16000 0.351613286
32000 1.43740557
64000 2.11986911
EOD
$d3 << EOD
500 0.008258902
1000 0.019630352
2000 0.035807998
4000 0.042608893
8000 0.112287105
16000 0.277993552
32000 0.778879211
64000 3.19177035
EOD
$d4 << EOD
500 0.040119837
1000 0.071826908
2000 0.128406609
4000 0.203173455
8000 0.619711339
16000 2.01433725
32000 5.12118373
64000 9.82464318
EOD
$d5 << EOD
500 0.10681081
1000 0.225733846
2000 0.388826769
4000 0.645223291
8000 2.3870729
16000 9.21621915
32000 20.6057341
64000 42.1176347
EOD
$d6 << EOD
500 0.44825761
1000 0.812615419
2000 1.9166691
4000 6.70699985
8000 17.9981457
16000 49.8925549
EOD
$d7 << EOD
500 0.009561723
1000 0.019436673
2000 0.022807313
4000 0.063569879
8000 0.188276357
16000 0.573693942
32000 1.58642469
64000 5.68787517
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-vi', $d4 using 1:2 with linespoints pointsize 1.2 title 'exhaustive', $d5 using 1:2 with linespoints pointsize 1.2 title 'augmented', $d6 using 1:2 with linespoints pointsize 1.2 title 'augmented-history', $d7 using 1:2 with linespoints pointsize 1.2 title 'naive'
unset output
