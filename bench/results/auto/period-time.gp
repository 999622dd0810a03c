set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s8/cx/.period-time.png.apsolve-tmp.14394.gnuplot'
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
1 0.0014763
2 0.003022884
4 0.011122255
6 0.012245906
30 0.097780677
60 0.195907712
EOD
$d1 << EOD
1 0.076121837
2 0.410265987
4 3.50734689
EOD
$d2 << EOD
1 0.002556508
2 0.008854744
4 0.032871005
6 0.036762155
30 0.632153675
60 4.10198149
EOD
$d3 << EOD
1 0.001889733
2 0.003997162
4 0.011371468
6 0.011479884
30 0.098775554
60 0.196840111
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
