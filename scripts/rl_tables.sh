#!/bin/bash
# The RL tables of the uncertainty-aware search (docs/findings.md, "RL tables"): every searching policy
# with seg_rgbd, rows ground_truth / latest / weighted_averaging, shortest-path and search
# tuning (the paper's RL table keeps its ground-truth, one-step and best rows). Each (policy, tuning) is one evaluate.py call run as Ray tasks (identical results to
# a local run); results in results/rl/. Set N (episodes, default 200), STEPS (default 500),
# RAY (default "--ray"; "--ray auto" on a cluster, "" to run locally), PERCEPTION (seg_rgbd),
# RESUME_FROM (a folder of earlier results, e.g. docs/results/rl: each run extends its file to N
# episodes with evaluate.py --resume, running only the episodes it lacks), METHODS (replaces
# each config's method list, e.g. METHODS=all for every method of the paper's RL table; the
# file then ends in _all, or _methods for another list; METHODS=others runs the paper's rows
# the config does not, into _methods, so the two files together are the whole table).
# DRY_RUN=1 prints the evaluate.py commands instead of running them.
# usage: scripts/rl_tables.sh [POLICY_CONFIG ...]   (default: all of them, see CONFIGS)
set -e
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
cd "$(dirname "$0")/.."
N=${N:-200}; STEPS=${STEPS:-500}; RAY=${RAY---ray}; PERCEPTION=${PERCEPTION:-seg_rgbd}
PY=${PY:-python}
# Policies whose ground-truth row equals another's (no candidates with ground truth; the
# ground_truth method has no parameters to tune) skip it.
declare -A CONFIGS=(
  [frontier]="--policy frontier --methods ground_truth,latest,weighted_averaging"
  [frontier_search]="--policy frontier --tuning search --methods weighted_averaging"
  [frontier_verify]="--policy frontier_verify --tuning search --methods weighted_averaging"
  [ppo_gt]="--policy ppo --checkpoint ppo_gt --methods ground_truth,latest,weighted_averaging"
  [ppo_gt_search]="--policy ppo --checkpoint ppo_gt --tuning search --methods weighted_averaging"
  [ppo_scratch]="--policy ppo --checkpoint ppo_scratch --methods ground_truth,latest,weighted_averaging"
  [ppo_belief]="--policy ppo --checkpoint ppo_belief --tuning search --methods ground_truth,latest,weighted_averaging"
  [frontier_found]="--policy frontier_found --tuning search --methods weighted_averaging"
  [ppo_belief_found]="--policy ppo_found --checkpoint ppo_belief --tuning search --methods weighted_averaging"
)
names=("$@"); [ ${#names[@]} -eq 0 ] && names=(frontier frontier_search frontier_verify frontier_found ppo_gt ppo_gt_search ppo_scratch ppo_belief ppo_belief_found)
mkdir -p results/rl
for name in "${names[@]}"; do
  [ -n "${CONFIGS[$name]}" ] || { echo "unknown config $name; known: ${!CONFIGS[*]}" >&2; exit 2; }
  config=${CONFIGS[$name]}; file="${name}_${PERCEPTION}"
  if [ -n "${METHODS:-}" ]; then
    methods=$METHODS
    if [ "$METHODS" = others ]; then  # the paper's RL rows this config does not run (nor skips: ground_truth, latest)
      methods=$($PY -c "import sys; from objnav_env.mapping.methods.configs import PAPER_ROWS; own = {'ground_truth', 'latest', *sys.argv[1].split(',')}; print(','.join(s.key for s in PAPER_ROWS if s.key not in own))" "${config##*--methods }")
    fi
    config="${config%%--methods *}--methods $methods"
    [ "$METHODS" = all ] && file="${file}_all" || file="${file}_methods"
  fi
  resume=(--force)  # a regeneration replaces the last one's file
  [ -n "${RESUME_FROM:-}" ] && resume=(--resume "$RESUME_FROM/${file}.json")
  # shellcheck disable=SC2086
  ${DRY_RUN:+echo} $PY evaluate.py $config --perception "$PERCEPTION" "${resume[@]}" \
      --split val --episodes "$N" --max-steps "$STEPS" $RAY --no-progress --out "results/rl/${file}.json"
done
