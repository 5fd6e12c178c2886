# Quick start: `make eval` (set up + evaluate the expert on val) and `make test`.
.PHONY: setup setup-eval eval test test-slow lint lint-imports docs dataset bench tables tune fit-perception rl-tables stubborn-released released-semantics paper

setup:
	bash scripts/setup.sh

# Only what evaluation needs (no test tools, Ray or other RL libraries): `make test` adds them.
setup-eval:
	EXTRAS= bash scripts/setup.sh

eval: setup-eval
	.venv/bin/python evaluate.py --policy shortest_path --perception gt --split val --episodes 50 --out results/expert_gt_val.json --force

# The default suite; the last line is its CPU time (user + sys) against the budget of 12 CPU-min.
test: setup
	.venv/bin/python scripts/cpu_time.py --budget-min 12 --label tests -- .venv/bin/python -m pytest -q

lint-imports: setup
	.venv/bin/python scripts/lint_imports.py

# ruff (pyproject.toml [tool.ruff]: line length 100) and the import contracts, as .ci/run runs them.
lint: setup
	.venv/bin/ruff check .
	.venv/bin/ruff format --check .
	.venv/bin/python scripts/lint_imports.py

test-slow: setup
	.venv/bin/python -m pytest -q -m slow

# The docs site (mkdocs.yml, docs/): fails on any warning; `mkdocs serve` previews it.
docs: setup
	.venv/bin/python -m mkdocs build --strict

dataset: setup
	.venv/bin/python -m objnav_env.pipelines.build_dataset --out scenes

bench: setup
	.venv/bin/python benchmarks/performance.py --out docs/results/performance.json

# Every table compared with the paper, in one resumable run (objnav-paper): the stand-in models'
# shortest-path tables, Stubborn as the released code fits it beside ours, the shipped agent's RL
# table, the fidelity reports and the figures, in results/paper/ (docs/evaluation.md, "The whole
# paper in one command").
paper: setup
	.venv/bin/python -m objnav_env.pipelines.paper --ray

# The paper's shortest-path tables for every shipped perception model (all 300 val episodes,
# the released arrival protocol), plus seg_rgbd under the old until-found protocol for comparison.
MODELS ?= standin_emsanet standin_segformer noisy seg_rgb seg_rgbd detector seg_rgbd_indomain seg_rgbd_fov58
PROB_MODELS ?= standin_emsanet standin_segformer noisy seg_rgb seg_rgbd seg_rgb_indomain seg_rgbd_indomain seg_rgbd_fov58
tables: setup
	for m in $(MODELS); do \
	  .venv/bin/python evaluate.py --policy shortest_path --perception $$m --methods all --split val \
	    --episodes 300 --out results/shortest_path_$$m.json --figures results/figures --force --no-progress || exit 1; \
	done
	.venv/bin/python evaluate.py --policy shortest_path --perception seg_rgbd --methods all --split val \
	  --episodes 300 --sp-until-found --out results/shortest_path_seg_rgbd_until_found.json --force --no-progress

# Stubborn two ways (ours, and as the paper's released code fits it: on every observed cell,
# not tuned) beside each other in the shortest-path table, for the models compared with the paper.
STUBBORN_MODELS ?= seg_rgb seg_rgbd seg_rgbd_fov58
stubborn-released: setup
	for m in $(STUBBORN_MODELS); do \
	  .venv/bin/python -m objnav_env.pipelines.fit_stubborn --perception $$m --negatives observed --update-shipped --no-progress || exit 1; \
	  .venv/bin/python evaluate.py --policy shortest_path --perception $$m --methods stubborn/uncalibrated,stubborn_released/uncalibrated \
	    --split val --episodes 300 --out results/shortest_path_$${m}_stubborn.json --force --no-progress || exit 1; \
	done

# hits_views and skill_fusion as the released code runs them, beside ours, and every method with
# the released height cut (docs/aggregation.md, "The released code's semantics, measured");
# 300 val episodes per model.
released-semantics: setup
	for m in $(STUBBORN_MODELS); do \
	  .venv/bin/python evaluate.py --policy shortest_path --perception $$m --methods hits_views,hits_views_released,skill_fusion,skill_fusion_released \
	    --split val --episodes 300 --out results/shortest_path_$${m}_released.json --force --no-progress || exit 1; \
	done
	for m in seg_rgbd seg_rgbd_fov58; do \
	  .venv/bin/python evaluate.py --policy shortest_path --perception $$m --methods all --height-cut cells \
	    --split val --episodes 300 --out results/shortest_path_$${m}_height_cut_cells.json --force --no-progress || exit 1; \
	done

# Re-fit Stubborn's classifiers and re-tune every method (replaces objnav_env/mapping/methods/tuned/).
tune: setup
	for m in $(PROB_MODELS); do .venv/bin/python -m objnav_env.pipelines.fit_stubborn --perception $$m --update-shipped || exit 1; done
	for m in $(PROB_MODELS) detector detector_indomain; do .venv/bin/python -m objnav_env.pipelines.tune_methods --perception $$m --update-shipped || exit 1; done

# Fit the stand-ins for the paper's networks to their published shortest-path tables (TPE,
# resumable from results/fit_perception/*.optuna.db), then fit Stubborn's classifier and tune
# every method for each fitted model, as `make tune` does for the others (docs/perception.md,
# "Stand-ins fitted to the paper").
NETWORKS ?= emsanet segformer
FIT_TRIALS ?= 50
fit-perception: setup
	for n in $(NETWORKS); do \
	  .venv/bin/python -m objnav_env.pipelines.fit_perception --network $$n --trials $(FIT_TRIALS) --update-shipped --no-progress || exit 1; \
	  .venv/bin/python -m objnav_env.pipelines.fit_stubborn --perception standin_$$n --update-shipped --no-progress || exit 1; \
	  .venv/bin/python -m objnav_env.pipelines.tune_methods --perception standin_$$n --update-shipped --no-progress || exit 1; \
	done

# The uncertainty-aware search's RL tables (seg_rgbd; every searching policy, both tuning
# profiles) as Ray tasks; N episodes per row (default 200). See scripts/rl_tables.sh.
rl-tables: setup
	PY=.venv/bin/python bash scripts/rl_tables.sh
