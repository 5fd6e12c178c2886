# `pip install pre-commit && pre-commit install`: the checks .ci/run makes, before each commit.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --fix
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types: [python]
      - id: import-contracts
        name: import contracts (layers, no cycles)
        entry: python scripts/lint_imports.py
        language: system
        pass_filenames: false
        types: [python]
