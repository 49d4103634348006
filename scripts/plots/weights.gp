# SPDX-License-Identifier: BSD-3-Clause
# The weight of every demonstration over time, segmented metric (setting b), query (6, 2.5).
if (fmt eq 'png') set terminal pngcairo size 900,560 font ',10'; else set terminal svg size 900,560 font 'sans,10'
set datafile separator ','
set key outside right
set xlabel 't [s]'
set ylabel 'weight'
set title 'Weights over time, segmented metric, query (6, 2.5)'
file = out.'/blend/b-3-segmented-weights.csv'
plot for [c=2:16] file using 1:c with lines lw 2 title columnheader(c)
