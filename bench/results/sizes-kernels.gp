set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/sizes-kernels.png.tmp'
set logscale xy
set grid
set key top left box opaque
set title 'sizes: AP-PI kernels, single thread'
set xlabel 'joint actions |A| = n^2 (two factors of n values)'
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
4 2.7381e-05
9 2.3345e-05
16 2.8886e-05
36 7.5465e-05
64 0.000140117
144 0.000450622
256 0.000627188
576 0.001109631
1024 0.001517569
EOD
$d1 << EOD
4 2.3936e-05
9 2.6355e-05
16 4.40895e-05
36 0.000179483
64 0.0003505755
144 0.0008648375
256 0.0036298215
576 0.008018087
1024 0.010965199
EOD
$d2 << EOD
4 7.7197e-05
9 9.9801e-05
16 0.000151189
36 0.00052858
64 0.000825016
144 0.006062094
256 0.008057527
576 0.0173153
1024 0.024289276
EOD
$d3 << EOD
4 0.000826429
9 0.007547513
16 0.011557797
36 0.115683947
64 0.369494075
144 1.94251118
256 6.09816235
576 31.9067715
1024 73.7038106
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'evaluation L-cycle', $d1 using 1:2 with linespoints pointsize 1.2 title 'optimality backup, one phase', $d2 using 1:2 with linespoints pointsize 1.2 title 'improvement, factored (all phases)', $d3 using 1:2 with linespoints pointsize 1.2 title 'improvement, plain (all phases)'
unset output
