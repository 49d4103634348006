# SPDX-License-Identifier: BSD-3-Clause
# Learning curves on the leave-one-out cost (setting b): best cost against cost evaluations.
if (fmt eq 'png') set terminal pngcairo size 1000,480 font ',10'; else set terminal svg size 1000,480 font 'sans,10'
set datafile separator ','
set key top right
set xlabel 'cost evaluations'
set ylabel 'leave-one-out cost (best so far)'
set logscale x
set multiplot layout 1,2
set title 'one piece'
plot for [a in 'lbfgs cmaes power pi2 pg'] out.'/curves/b-1-'.a.'.csv' every ::1 using 2:4 with linespoints pt 7 ps 0.4 title a
set title 'pieces at t = 1, 2.5, 4'
plot for [a in 'lbfgs cmaes power pi2 pg'] out.'/curves/b-3-'.a.'.csv' every ::1 using 2:4 with linespoints pt 7 ps 0.4 title a
unset multiplot
