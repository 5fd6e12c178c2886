# The documentation site: `mkdocs build --strict` (make docs) writes site/, `mkdocs serve` previews it.
site_name: objnav_env
docs_dir: docs
site_dir: site
theme:
  name: mkdocs

nav:
  - Overview: index.md
  - Design and architecture: design.md
  - Install and quick start: install.md
  - Using the env: env.md
  - Perception: perception.md
  - Aggregation methods: aggregation.md
  - Dataset: dataset.md
  - Evaluate: evaluation.md
  - Train the PPO agent: training.md
  - Findings: findings.md
  - Scale out with Ray: ray.md
  - Other RL libraries: integrations.md
  - Tests: testing.md
  - Reliability: reliability.md
  - Performance: performance.md
  - Layout: layout.md
  - Extending the suite: extending.md
  - "Model card: seg_rgbd at --shift 2": results/seg_rgbd_shift2_card.md

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
