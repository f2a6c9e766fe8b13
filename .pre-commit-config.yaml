# pre-commit (https://pre-commit.com): `pip install pre-commit && pre-commit install` once,
# then ruff and mypy run on every commit, with the same settings as tests/quality/test_lint.py.
# The hooks are local: they use the tools of the project's environment (.venv/bin first, from
# `bash scripts/setup.sh`), so their versions are the ones pyproject.toml installs.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: bash -c 'exec "$(test -x .venv/bin/ruff && echo .venv/bin/ruff || echo ruff)" check solver app tests benchmarks examples'
        language: system
        types: [python]
        pass_filenames: false
      - id: ruff-format
        name: ruff format (check)
        entry: bash -c 'exec "$(test -x .venv/bin/ruff && echo .venv/bin/ruff || echo ruff)" format --check solver app tests benchmarks scripts examples'
        language: system
        types: [python]
        pass_filenames: false
      - id: mypy
        name: "mypy over solver, app, tests, benchmarks and examples (pyproject's [tool.mypy] files)"
        entry: bash -c 'exec "$(test -x .venv/bin/python && echo .venv/bin/python || echo python3)" -m mypy'
        language: system
        types: [python]
        pass_filenames: false
