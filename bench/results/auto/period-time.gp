set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.period-time.png.apsolve-tmp.26368.gnuplot'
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
1 0.041221083
2 0.046177996
4 0.017550066
6 0.058648214
30 0.168909701
60 0.199656918
EOD
$d1 << EOD
1 0.217660096
2 1.38954953
4 8.08165155
EOD
$d2 << EOD
1 0.002838105
2 0.010936971
4 0.079499589
6 0.087609826
30 2.01245857
EOD
$d3 << EOD
1 0.002467053
2 0.004009921
4 0.037176227
6 0.046666232
30 0.12934355
60 0.222817826
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
