#!/bin/bash
# SPDX-License-Identifier: BSD-3-Clause
# One batch experiment per Slurm array task: the paper experiment (scripts/paper.mk)
# or the generalization benchmark (scripts/generalize.mk) for one seed, and for the
# paper one query, per task. Slurm does the scheduling; each task is the same Make run
# as on a workstation, so its outputs are byte for byte those of `make -j`.
#
#   sbatch --array=0-2 scripts/slurm/array.sbatch MAKEFILE OUT SETTING...
#
# MAKEFILE: absolute path of paper.mk or generalize.mk (sbatch runs a copy of this
# script, so paths are not taken relative to it). OUT: the folder under which task i
# writes OUT/seed-S (or OUT/seed-S-query-Q). SETTING: one per array task, "S" (a seed)
# or "S:Q" (a seed and the paper's test query, e.g. 2:7,2). TSM_MAKE_ARGS: more
# arguments for make, e.g. "BIN=/opt/tsm/bin PLOTS=0". Make runs with as many jobs as
# the task has CPUs (sbatch --cpus-per-task).
#SBATCH --job-name=tsm-array
#SBATCH --cpus-per-task=1
set -euo pipefail
if [ $# -lt 3 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "usage: sbatch --array=0-N array.sbatch MAKEFILE OUT SETTING... (one SETTING per array task)" >&2
  exit 2
fi
makefile=$1 out=$2
shift 2
settings=("$@")
task=$SLURM_ARRAY_TASK_ID
if [ "$task" -ge "${#settings[@]}" ]; then
  echo "array task $task has no setting: ${#settings[@]} given (sbatch --array=0-$((${#settings[@]} - 1)))" >&2
  exit 2
fi
setting=${settings[$task]}
seed=${setting%%:*}
args=(SEED="$seed")
folder=$out/seed-$seed
if [ "$setting" != "$seed" ]; then
  query=${setting#*:}
  args+=(QUERY="$query")
  folder=$folder-query-$query
fi
# shellcheck disable=SC2086  # TSM_MAKE_ARGS is a list of make arguments
exec make -f "$makefile" OUT="$folder" "${args[@]}" ${TSM_MAKE_ARGS:-} -j "${SLURM_CPUS_PER_TASK:-1}"
