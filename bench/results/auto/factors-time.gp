set terminal pngcairo size 960,640 noenhanced font ',10'
set output '/tmp/s6/15b-cx3/.factors-time.png.apsolve-tmp.26368.gnuplot'
set logscale xy
set grid
set key top left box opaque
set title 'factors: time to the tolerance (median; skipped points absent)'
set xlabel 'joint actions |A| = 2^K (K binary factors)'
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
2 0.012449461
4 0.005132001
8 0.032197519
16 0.045081541
32 0.047025731
64 0.099320605
128 0.138345358
256 0.301651091
EOD
$d1 << EOD
2 1.36464105
4 1.12006011
8 1.32126181
16 1.279236
32 1.44839188
64 1.63169978
128 1.66133877
256 1.9113763
EOD
$d2 << EOD
2 0.004018831
4 0.008033781
8 0.035498867
16 0.024026015
32 0.086870755
64 0.084366917
128 0.156788358
256 0.310985952
EOD
$d3 << EOD
2 0.004235832
4 0.011619878
8 0.006350831
16 0.055487866
32 0.043428313
64 0.174158769
128 0.159246867
256 0.35055231
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/auto'
unset output
