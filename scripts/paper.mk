# SPDX-License-Identifier: BSD-3-Clause
# The paper's simulated experiment (Hangl, Ugur, Piater, section IV), end to end.
# Every step is a file target (the tools it runs are prerequisites too), so `make -j`
# works and a rerun does only what changed:
#
#   make -f scripts/paper.mk BIN=build/bin OUT=out/paper -j2
#
# Three settings:
#   a  as the paper and its authors' code ran it: bandwidth fixed at 1, M normalized
#      to M[0][0] = 1, MDS initial metrics, PoWER with the ground-truth reward at the
#      test query (6, 2.5); segmented with the widest-gap threshold (--widest-gap:
#      the paper sets its threshold by hand; under segment's default threshold, 1,
#      the relearned pieces either side of 3.25 are 0.80 apart and merge);
#   b  the Gaussian kernel (paper eq. 1) on the MDS matrices with its bandwidth
#      learned, leave-one-out cost, L-BFGS on its exact gradient;
#   c  tsm's defaults: each piece's kernel (Gaussian or local-linear, with its ridge),
#      matrix (MDS or standardized) and bandwidth chosen by nested leave-one-out, then
#      L-BFGS (which keeps the pieces whose standardized matrix was chosen).
# Metrics: 1 piece; pieces at t = 1, 2.5, 4 (then segmented); b also 10 uniform
# pieces and the extrema split, both segmented. Each metric's blend is scored at the
# test query and at 40 held-out queries drawn uniformly from h in [3, 11] x v in [1, 3].
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST)))..)
BIN ?= $(ROOT)/build/bin
OUT ?= $(ROOT)/out/paper
TASK ?= $(ROOT)/data/tasks/paper-synthetic.yaml
PYTHON ?= /usr/bin/python3
SEED ?= 1
QUERY ?= 6,2.5
HELD_OUT ?= 40
PLOTS ?= 1

REFINE_a = --algorithm power --cost truth --task $(TASK) --query $(QUERY) --normalization m00 --fix-alpha \
           --seed $(SEED) --threads 1 -q
REFINE_b = --algorithm lbfgs -q
ALGORITHMS = lbfgs cmaes power pi2 pg

METRICS_a = a-1-init a-1-refined a-3-init a-3-refined a-3-segmented
METRICS_b = b-1-init b-1-refined b-3-init b-3-refined b-3-segmented b-10-refined b-10-segmented \
            b-ext-refined b-ext-segmented
METRICS_c = c-1-init c-1-refined c-3-init c-3-refined
METRICS = $(METRICS_a) $(METRICS_b) $(METRICS_c)
EVALS = $(patsubst %,$(OUT)/eval/%.csv,$(METRICS))
CURVES = $(foreach p,1 3,$(foreach a,$(ALGORITHMS),$(OUT)/curves/b-$(p)-$(a).csv))
PLOT_FILES = $(foreach f,fig2a fig2b learning-curves weights,$(OUT)/plots/$(f).png $(OUT)/plots/$(f).svg)

.PHONY: all plots
.DELETE_ON_ERROR:
# Keep what pattern chains make along the way (the blends the plots read).
.PRECIOUS: $(OUT)/blend/%.csv $(OUT)/%.json $(OUT)/eval/%.csv $(OUT)/curves/%.csv
all: $(OUT)/results.md $(if $(filter 1,$(PLOTS)),plots)
plots: $(PLOT_FILES)

$(OUT)/demos/dataset.json: $(TASK) $(BIN)/simulate-lwr
	$(BIN)/simulate-lwr demos $(TASK) -o $(OUT)/demos
$(OUT)/dmps.json: $(OUT)/demos/dataset.json $(BIN)/dmp-fit
	$(BIN)/dmp-fit $< -o $@ -q
$(OUT)/truth.csv: $(TASK) $(BIN)/simulate-lwr
	@mkdir -p $(OUT)
	$(BIN)/simulate-lwr truth $(TASK) --query $(QUERY) -o $@
$(OUT)/queries.csv: $(TASK) $(BIN)/simulate-lwr
	@mkdir -p $(OUT)
	$(BIN)/simulate-lwr queries $(TASK) --count $(HELD_OUT) --seed $(SEED) -o $@

# Initial metrics by multidimensional scaling.
$(OUT)/a-1-init.json: $(OUT)/dmps.json $(BIN)/metric-init
	$(BIN)/metric-init $< -o $@ --alpha paper -q
$(OUT)/a-3-init.json: $(OUT)/dmps.json $(BIN)/metric-init
	$(BIN)/metric-init $< -o $@ --alpha paper --times 1,2.5,4 -q
$(OUT)/b-1-init.json: $(OUT)/dmps.json $(BIN)/metric-init
	$(BIN)/metric-init $< -o $@ --kernel gaussian --matrix mds -q
$(OUT)/b-3-init.json: $(OUT)/dmps.json $(BIN)/metric-init
	$(BIN)/metric-init $< -o $@ --kernel gaussian --matrix mds --times 1,2.5,4 -q
$(OUT)/b-10-init.json: $(OUT)/dmps.json $(BIN)/metric-init
	$(BIN)/metric-init $< -o $@ --kernel gaussian --matrix mds --pieces 10 -q
$(OUT)/b-ext-init.json: $(OUT)/dmps.json $(BIN)/metric-init
	$(BIN)/metric-init $< -o $@ --kernel gaussian --matrix mds --split extrema -q
$(OUT)/c-1-init.json: $(OUT)/dmps.json $(BIN)/metric-init
	$(BIN)/metric-init $< -o $@ -q
$(OUT)/c-3-init.json: $(OUT)/dmps.json $(BIN)/metric-init
	$(BIN)/metric-init $< -o $@ --times 1,2.5,4 -q

# Refinement and segmentation, per setting.
$(OUT)/a-%-refined.json: $(OUT)/a-%-init.json $(OUT)/dmps.json $(BIN)/metric-refine
	@mkdir -p $(OUT)/curves
	$(BIN)/metric-refine $(OUT)/dmps.json --metric $< -o $@ $(REFINE_a) --log $(OUT)/curves/a-$*-power.csv
$(OUT)/b-%-refined.json: $(OUT)/b-%-init.json $(OUT)/dmps.json $(BIN)/metric-refine
	$(BIN)/metric-refine $(OUT)/dmps.json --metric $< -o $@ $(REFINE_b)
$(OUT)/c-%-refined.json: $(OUT)/c-%-init.json $(OUT)/dmps.json $(BIN)/metric-refine
	$(BIN)/metric-refine $(OUT)/dmps.json --metric $< -o $@ $(REFINE_b)
$(OUT)/a-%-segmented.json: $(OUT)/a-%-refined.json $(OUT)/dmps.json $(BIN)/segment
	$(BIN)/segment $(OUT)/dmps.json --metric $< -o $@ --widest-gap $(REFINE_a)
$(OUT)/b-%-segmented.json: $(OUT)/b-%-refined.json $(OUT)/dmps.json $(BIN)/segment
	$(BIN)/segment $(OUT)/dmps.json --metric $< -o $@ $(REFINE_b)

# Learning curves of every algorithm on the leave-one-out cost (setting b).
$(OUT)/curves/b-%.csv: $(OUT)/dmps.json $(OUT)/b-1-init.json $(OUT)/b-3-init.json
	@mkdir -p $(OUT)/curves
	$(BIN)/metric-refine $(OUT)/dmps.json --metric $(OUT)/b-$(firstword $(subst -, ,$*))-init.json \
	  -o $(OUT)/curves/b-$*.json --algorithm $(lastword $(subst -, ,$*)) --seed $(SEED) --log $@ 2> $(OUT)/curves/b-$*.txt

# Scores: the blend at the test query and at the held-out queries.
$(OUT)/eval/%.csv: $(OUT)/%.json $(OUT)/dmps.json $(OUT)/queries.csv $(BIN)/blend $(ROOT)/scripts/paper_eval.py
	@mkdir -p $(OUT)/eval
	$(PYTHON) $(ROOT)/scripts/paper_eval.py --bin $(BIN) --task $(TASK) --dmps $(OUT)/dmps.json --metric $< \
	  --query $(QUERY) --queries $(OUT)/queries.csv -o $@
$(OUT)/blend/%.csv: $(OUT)/%.json $(OUT)/dmps.json $(BIN)/blend
	@mkdir -p $(OUT)/blend
	$(BIN)/blend $(OUT)/dmps.json --metric $< --query $(QUERY) -o $@ --weights-out $(OUT)/blend/$*-weights.csv -q

$(OUT)/results.md: $(EVALS) $(CURVES) $(patsubst %,$(OUT)/%.json,$(METRICS)) $(ROOT)/scripts/paper_table.py
	$(PYTHON) $(ROOT)/scripts/paper_table.py --out $(OUT) -o $@

# Fig. 2 by scripts/plot (an error panel under the curves, the key beside them).
FIG2_a = --title 'Without segmentation: one metric, query (6, 2.5)' \
         --blend '$(OUT)/blend/a-1-init.csv=initial metric (MDS)' --blend '$(OUT)/blend/a-1-refined.csv=after refinement (PoWER)'
FIG2_b = --title 'With segmentation: metrics at t = 1, 2.5, 4, query (6, 2.5)' \
         --blend '$(OUT)/blend/a-3-init.csv=initial metrics (MDS)' \
         --blend '$(OUT)/blend/a-3-segmented.csv=refined and segmented (PoWER)'
$(OUT)/plots/fig2a.png $(OUT)/plots/fig2a.svg: $(ROOT)/scripts/plot $(OUT)/truth.csv $(OUT)/blend/a-1-init.csv \
    $(OUT)/blend/a-1-refined.csv
	@mkdir -p $(OUT)/plots
	$(PYTHON) $(ROOT)/scripts/plot demos $(OUT)/demos/dataset.json --truth $(OUT)/truth.csv $(FIG2_a) -o $@
$(OUT)/plots/fig2b.png $(OUT)/plots/fig2b.svg: $(ROOT)/scripts/plot $(OUT)/truth.csv $(OUT)/blend/a-3-init.csv \
    $(OUT)/blend/a-3-segmented.csv
	@mkdir -p $(OUT)/plots
	$(PYTHON) $(ROOT)/scripts/plot demos $(OUT)/demos/dataset.json --truth $(OUT)/truth.csv $(FIG2_b) -o $@
$(OUT)/plots/%.png $(OUT)/plots/%.svg: $(ROOT)/scripts/plots/%.gp $(OUT)/truth.csv \
    $(patsubst %,$(OUT)/blend/%.csv,a-1-init a-1-refined a-3-init a-3-segmented b-3-segmented) $(CURVES)
	@mkdir -p $(OUT)/plots
	gnuplot -e "out='$(OUT)'; fmt='png'" $< > $(OUT)/plots/$*.png.tmp && mv $(OUT)/plots/$*.png.tmp $(OUT)/plots/$*.png
	gnuplot -e "out='$(OUT)'; fmt='svg'" $< > $(OUT)/plots/$*.svg.tmp && mv $(OUT)/plots/$*.svg.tmp $(OUT)/plots/$*.svg
