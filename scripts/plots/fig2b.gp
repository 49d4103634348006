# SPDX-License-Identifier: BSD-3-Clause
# The analog of the paper's Fig. 2 (b): metrics at t = 1, 2.5, 4, segmented (setting a).
if (fmt eq 'png') set terminal pngcairo size 900,560 font ',11'; else set terminal svg size 900,560 font 'sans,11'
set datafile separator ','
set key top left
set xlabel 't [s]'
set ylabel 'y'
set title 'With segmentation: metrics at t = 1, 2.5, 4, query (6, 2.5)'
plot out.'/truth.csv' every ::1 using 1:2 with lines lw 3 lc rgb '#d62728' title 'ground truth', \
     out.'/blend/a-3-init.csv' every ::1 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'initial metrics (MDS)', \
     out.'/blend/a-3-segmented.csv' every ::1 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'refined and segmented (PoWER)'
