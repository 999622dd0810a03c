set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.successors-time.png.apsolve-tmp.26368.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'successors: time to the tolerance (median; skipped points absent)'
set xlabel 'successors per (s,a) pair'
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
1 0.019588279
2 0.022585703
4 0.048510527
8 0.043291151
16 0.088296733
32 0.177548884
64 0.423241345
128 0.828988632
EOD
$d1 << EOD
1 0.068241569
2 0.83513404
EOD
$d2 << EOD
1 0.071266708
2 0.05872482
4 0.035958725
8 0.047884747
16 0.084795802
32 0.098290986
64 0.314394747
128 1.08436486
EOD
$d3 << EOD
1 0.020379873
2 0.047510271
4 0.034645313
8 0.033123566
16 0.081498619
32 0.19832668
64 0.470088259
128 0.840201651
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
