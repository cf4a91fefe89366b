# `pip install pre-commit && pre-commit install` runs these on every commit; `make lint` runs the
# same ruff rules (pyproject.toml [tool.ruff]) over the whole tree.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.8
    hooks:
      - id: ruff-check
  - repo: https://github.com/pre-commit/pre-commit-hooks
    rev: v6.0.0
    hooks:
      - id: end-of-file-fixer
        exclude: ^reports/
      - id: trailing-whitespace
        exclude: ^reports/
      - id: check-yaml
      - id: check-toml
      - id: check-added-large-files
        args: ["--maxkb=2000"]
