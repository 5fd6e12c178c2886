#!/bin/bash
# The RL rows (docs/training.md) for one policy: ground truth on the first 100 val episodes, each
# learned perception model with its one-step and its best method on the first 30.
# usage: scripts/rl_rows.sh POLICY [CHECKPOINT]      (results in results/POLICY_*.json)
set -e
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
cd "$(dirname "$0")/.."
policy=$1; extra=()
[ -n "$2" ] && extra=(--checkpoint "$2")
python evaluate.py --policy "$policy" "${extra[@]}" --perception gt --episodes 100 --out "results/${policy}_gt.json"
for p in seg_rgbd seg_rgb noisy; do
  python evaluate.py --policy "$policy" "${extra[@]}" --perception $p --aggregators latest,weighted_averaging \
      --episodes 30 --out "results/${policy}_$p.json"
done
python evaluate.py --policy "$policy" "${extra[@]}" --perception detector --aggregators latest,skill_fusion \
    --episodes 30 --out "results/${policy}_detector.json"
