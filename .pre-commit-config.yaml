# pre-commit (pip install pre-commit && pre-commit install): the same checks as .ci/run, run
# with the tools of the project's virtual environment (language: system), so no hook needs a
# network download and the versions are those pinned by the dev extra.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: ruff format --force-exclude
        language: system
        types: [python]
      - id: mypy
        name: mypy (package and studies)
        entry: mypy acr_des studies
        language: system
        types: [python]
        pass_filenames: false
