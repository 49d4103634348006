# SPDX-License-Identifier: BSD-3-Clause
# Each method's mean error on each task over the best peer's (1: as good as the best
# peer; below 1: better), log scale, one cluster per method, one bar per task.
# Data: generalize.py table --plot-data (tab-separated, a header row); `columns` is
# the number of its columns, `output` the SVG to write.
set terminal svg size 1200,560 font 'sans,11'
set output output
set datafile separator '\t'
set datafile missing 'nan'
set style data histograms
set style histogram clustered gap 1
set style fill solid 0.85 border -1
set logscale y
set grid ytics
set key outside right top
set ylabel 'mean error / best peer (log)'
set title 'Generalization to held-out situations (scripts/generalize.mk)'
plot for [c=2:columns] data using c:xtic(1) title columnheader(c)
