# Quick start: `make eval` (set up + evaluate the expert on val) and `make test`.
.PHONY: setup eval test test-slow dataset bench

setup:
	bash scripts/setup.sh

eval: setup
	.venv/bin/python evaluate.py --policy shortest_path --perception gt --split val --episodes 50 --out results/expert_gt_val.json

test: setup
	.venv/bin/python -m pytest -q

test-slow: setup
	.venv/bin/python -m pytest -q -m slow

dataset: setup
	.venv/bin/python -m objnav_env.scene.build --out scenes

bench: setup
	.venv/bin/python benchmarks/step_throughput.py
