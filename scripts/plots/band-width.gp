# SPDX-License-Identifier: BSD-3-Clause
# scripts/band_eval.py's extrapolation check: the predictive band's mean sd at each
# query against its distance beyond the paper grid (delta, the L-infinity excess over
# the half-span; 0: inside), filled where blend warned of extrapolation.
#   gnuplot -e "data='OUT/width.tsv'; output='OUT/width.svg'" scripts/plots/band-width.gp
set terminal svg size 720,420 font 'sans,10'
set output output
set datafile separator '\t'
set key top left
set xlabel 'distance beyond the demonstrations (delta, fraction of the half-span)'
set ylabel 'mean band sd'
set title 'The band against the distance outside (paper task)'
plot data using 1:($2 == 0 ? $3 : 1/0) skip 1 with points pt 6 ps 0.8 lc rgb '#2166ac' title 'no warning', \
     data using 1:($2 == 1 ? $3 : 1/0) skip 1 with points pt 7 ps 0.8 lc rgb '#b2182b' title 'extrapolation warning'
