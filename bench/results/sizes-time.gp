set terminal pngcairo size 960,640 noenhanced font ',10'
set output 'bench/results/sizes-time.png.tmp'
set logscale xy
set grid
set key top left box opaque
set title 'sizes: time to the tolerance (median; skipped points absent)'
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
4 0.019619191
9 0.01905358
16 0.026474632
36 0.060565618
64 0.090566528
144 0.21309276
256 0.361187772
576 1.05983397
1024 1.97800821
EOD
$d1 << EOD
4 2.64891033
9 3.23929427
16 2.62302199
36 2.9883218
64 3.22767536
144 3.71477257
256 3.80563529
576 3.45673882
1024 3.37624018
EOD
$d2 << EOD
4 0.014955319
9 0.030913624
16 0.015833387
36 0.054150068
64 0.079381715
144 0.15845004
256 0.258976652
576 0.402612213
1024 0.573554796
EOD
$d3 << EOD
4 0.021566663
9 0.034568008
16 0.064223598
36 0.114659508
64 0.217321331
144 0.607089018
256 1.26784873
576 2.20555757
1024 3.8672787
EOD
$d4 << EOD
4 0.078444093
9 0.155453615
16 0.329848305
36 1.03691936
64 2.30622629
144 8.40539072
256 21.7072103
EOD
$d5 << EOD
4 0.133979788
9 0.582598828
16 1.89367597
36 12.3708785
64 31.6712249
EOD
$d6 << EOD
4 0.668292575
9 7.5039588
16 48.3070033
EOD
$d7 << EOD
4 0.0202363
9 0.00744668
16 0.029281426
36 0.040575948
64 0.095564819
144 0.114288761
256 0.199439128
576 0.205333573
1024 0.200847299
EOD
plot $d0 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/sweeps', $d1 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/direct', $d2 using 1:2 with linespoints pointsize 1.2 title 'ap-pi/krylov', $d3 using 1:2 with linespoints pointsize 1.2 title 'ap-vi', $d4 using 1:2 with linespoints pointsize 1.2 title 'exhaustive', $d5 using 1:2 with linespoints pointsize 1.2 title 'augmented', $d6 using 1:2 with linespoints pointsize 1.2 title 'augmented-history', $d7 using 1:2 with linespoints pointsize 1.2 title 'naive'
unset output
