# SPDX-License-Identifier: BSD-3-Clause
# The generalization benchmark: tsm's defaults against its peers on the same data and
# the same held-out queries, every step a file target (`make -j` works, a rerun does
# only what changed):
#
#   make -f scripts/generalize.mk BIN=build/bin OUT=out/generalize -j2
#   make -f scripts/generalize.mk BIN=build/bin OUT=out/generalize -j2 quick
#   make -f scripts/generalize.mk BIN=build/bin OUT=out/generalize -j2 all-peers
#
# (quick, what scripts/demo runs: $(OUT)/table-quick.md, the table without LASA's 210
# folds, and no band evaluation; all-peers adds the slow peer runs, SLOW_LASA_METHODS,
# to the table.)
#
# Tasks: the paper task (40 held-out queries), LASA leave-one-out (210 folds; skipped
# when LASA is absent), a three-sub-task task (30 noisy demonstrations at random
# queries, 20 held-out), the same with each sub-task's duration depending on the query
# (timed-phase: tsm on registered sub-tasks against one DMP set per sub-task chained, the GPs and tsm without), and the robot tasks reach, obstacle-reach, pour and place (20
# held-out queries each). Methods: see scripts/generalize.py. Writes $(OUT)/table.md
# (method x task, with a paired bootstrap interval of tsm against the best peer) and,
# with PLOTS=1, $(OUT)/generalize.svg (each method's error over the best peer's); with
# BAND=1 (the default) also $(OUT)/band/band.md, tsm's predictive band against the GP's
# on the same tasks (scripts/band_eval.py: coverage, width, interval score, extrapolation),
# and its coverage and interval scores as a section of table.md.
SELF := $(abspath $(lastword $(MAKEFILE_LIST)))
ROOT := $(abspath $(dir $(SELF))..)
BIN ?= $(ROOT)/build/bin
OUT ?= $(ROOT)/out/generalize
PYTHON ?= /usr/bin/python3
LASA ?= $(abspath $(ROOT)/../shared/data/lasa)
SEED ?= 1
PLOTS ?= 1
BAND ?= 1
METHODS ?= tsm tsm-segmented nearest isotropic isotropic-ll gp gp-windows
# gp-windows on LASA (210 folds of a GP per window of every DOF) is the one slow run:
# alone it took longer than everything else together, so it is opt-in, with the
# all-peers target (make -f scripts/generalize.mk ... all-peers).
LASA_METHODS ?= tsm tsm-unbound nearest isotropic isotropic-ll gp
SLOW_LASA_METHODS = gp-windows
SIM_TASKS = paper reach obstacle-reach pour place
TASK_paper = paper-synthetic
TASK_reach = reach
TASK_obstacle-reach = obstacle-reach
TASK_pour = pour
TASK_place = place
HELD_OUT_paper = 40
HELD_OUT_reach = 20
HELD_OUT_obstacle-reach = 20
HELD_OUT_pour = 20
HELD_OUT_place = 20
G = $(PYTHON) $(ROOT)/scripts/generalize.py
TOOLS = $(addprefix $(BIN)/,simulate-lwr dmp-fit dmp-rollout metric-init metric-refine segment blend) $(ROOT)/scripts/generalize.py

SIM_RESULTS = $(foreach t,$(SIM_TASKS),$(foreach m,$(METHODS),$(OUT)/$(t)/$(m).csv))
THREE_RESULTS = $(foreach m,$(METHODS),$(OUT)/three-phase/$(m).csv)
TIMED_METHODS ?= tsm-aligned tsm-chained tsm tsm-segmented gp gp-dtw
TIMED_RESULTS = $(foreach m,$(TIMED_METHODS),$(OUT)/timed-phase/$(m).csv)
LASA_RESULTS = $(if $(wildcard $(LASA)/Angle/dataset.json),$(foreach m,$(LASA_METHODS),$(OUT)/lasa/$(m).csv))

.PHONY: all all-peers quick
.DELETE_ON_ERROR:
.SECONDARY:
all: $(OUT)/table.md $(if $(filter 1,$(PLOTS)),$(OUT)/generalize.svg) $(if $(filter 1,$(BAND)),$(OUT)/band/band.md)
# The tasks that finish quickly, the simulated tasks and the sub-task tasks: their
# table, without the LASA column, in $(OUT)/table-quick.md.
quick: $(OUT)/table-quick.md
# The slow results named as goals: .SECONDARY would not remake a missing one under an
# up-to-date table.
all-peers:
	$(MAKE) -f $(SELF) LASA_METHODS="$(LASA_METHODS) $(SLOW_LASA_METHODS)" \
	  $(if $(wildcard $(LASA)/Angle/dataset.json),$(foreach m,$(SLOW_LASA_METHODS),$(OUT)/lasa/$(m).csv)) all

$(OUT)/band/band.md: $(TOOLS) $(ROOT)/scripts/band_eval.py
	$(PYTHON) $(ROOT)/scripts/band_eval.py --bin $(BIN) --out $(OUT)/band --seed $(SEED) \
	  $(if $(wildcard $(LASA)/Angle/dataset.json),--lasa $(LASA))

# The simulated tasks: demonstrations on the task file's grid, DMPs, held-out queries.
$(OUT)/%/demos/dataset.json: $(TOOLS)
	$(BIN)/simulate-lwr demos $(ROOT)/data/tasks/$(TASK_$*).yaml -o $(OUT)/$*/demos
$(OUT)/%/queries.csv: $(TOOLS)
	@mkdir -p $(OUT)/$*
	$(BIN)/simulate-lwr queries $(ROOT)/data/tasks/$(TASK_$*).yaml --count $(HELD_OUT_$*) --seed $(SEED) -o $@
$(OUT)/three-phase/demos/dataset.json $(OUT)/three-phase/queries.csv &: $(ROOT)/scripts/generalize.py
	$(G) three-phase --out $(OUT)/three-phase --seed $(SEED)
$(OUT)/timed-phase/demos/dataset.json $(OUT)/timed-phase/queries.csv $(OUT)/timed-phase/segments.json $(OUT)/timed-phase/truth.csv $(OUT)/timed-phase/timing.json &: $(ROOT)/scripts/generalize.py
	$(G) timed-phase --out $(OUT)/timed-phase --seed $(SEED)
$(OUT)/%/dmps.json: $(OUT)/%/demos/dataset.json $(BIN)/dmp-fit
	$(BIN)/dmp-fit $< -o $@ -q

# Static pattern rules: only the methods' result files (a plain pattern would also
# match queries.csv, and for a task name longer than "queries" make would prefer it).
define sim_rule
$(foreach m,$(METHODS),$(OUT)/$(1)/$(m).csv): $(OUT)/$(1)/%.csv: $(OUT)/$(1)/dmps.json $(OUT)/$(1)/queries.csv $(TOOLS)
	$(G) run --kind sim --method $$* --bin $(BIN) --task $(ROOT)/data/tasks/$(TASK_$(1)).yaml \
	  --manifest $(OUT)/$(1)/demos/dataset.json --dmps $(OUT)/$(1)/dmps.json --queries $(OUT)/$(1)/queries.csv -o $$@
endef
$(foreach t,$(SIM_TASKS),$(eval $(call sim_rule,$(t))))

$(THREE_RESULTS): $(OUT)/three-phase/%.csv: $(OUT)/three-phase/dmps.json $(OUT)/three-phase/queries.csv $(TOOLS)
	$(G) run --kind three-phase --method $* --bin $(BIN) --manifest $(OUT)/three-phase/demos/dataset.json \
	  --dmps $(OUT)/three-phase/dmps.json --queries $(OUT)/three-phase/queries.csv -o $@

$(TIMED_RESULTS): $(OUT)/timed-phase/%.csv: $(OUT)/timed-phase/dmps.json $(OUT)/timed-phase/queries.csv $(TOOLS)
	$(G) run --kind timed-phase --method $* --bin $(BIN) --manifest $(OUT)/timed-phase/demos/dataset.json \
	  --dmps $(OUT)/timed-phase/dmps.json --queries $(OUT)/timed-phase/queries.csv \
	  --segments $(OUT)/timed-phase/segments.json -o $@

$(foreach m,$(LASA_METHODS),$(OUT)/lasa/$(m).csv): $(OUT)/lasa/%.csv: $(TOOLS)
	$(G) run --kind lasa --method $* --bin $(BIN) --data $(LASA) -o $@

$(OUT)/table.md $(OUT)/plot.tsv &: $(SIM_RESULTS) $(THREE_RESULTS) $(TIMED_RESULTS) $(LASA_RESULTS) $(if $(filter 1,$(BAND)),$(OUT)/band/band.md)
	$(G) table --out $(OUT) -o $(OUT)/table.md --plot-data $(OUT)/plot.tsv $(if $(filter 1,$(BAND)),--band $(OUT)/band/band.md)
$(OUT)/table-quick.md: $(SIM_RESULTS) $(THREE_RESULTS) $(TIMED_RESULTS)
	$(G) table --out $(OUT) -o $@ --skip lasa

$(OUT)/generalize.svg: $(OUT)/plot.tsv $(ROOT)/scripts/plots/generalize.gp
	gnuplot -e "data='$<'; output='$@.tmp'; columns=$$(head -1 $< | awk -F'\t' '{print NF}')" \
	  $(ROOT)/scripts/plots/generalize.gp && mv $@.tmp $@
