# pre-commit hooks for contributors (docs/contributing.md):
#     python -m pip install -e '.[dev]' && pre-commit install
# The same checks as CI (.ci/run), at the same versions: ruff is pinned here and in pyproject's
# test extra (tests/test_code_health.py checks that the two agree); mypy needs the package's
# dependencies to see their types, so it runs in your environment, where the test extra pins it.
minimum_pre_commit_version: "3.0.0"
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: python
        additional_dependencies: ["ruff==0.17.8"]
        types_or: [python, pyi]
        require_serial: true
      - id: ruff-format
        name: ruff format
        entry: ruff format --force-exclude
        language: python
        additional_dependencies: ["ruff==0.17.8"]
        types_or: [python, pyi]
        require_serial: true
      - id: mypy
        name: mypy
        # the whole package ([tool.mypy] files) whenever a file in it changes
        entry: mypy
        language: system
        files: ^hsv_jsbsim/.*\.pyi?$
        pass_filenames: false
        require_serial: true
