.PHONY: install test lint
install:
	python3 -m venv .venv && . .venv/bin/activate && pip install torch==2.13.0 -e ".[dev]"
test:
	. .venv/bin/activate && MUJOCO_GL=egl python -m pytest -q -n 2 --dist loadfile
lint:
	. .venv/bin/activate && ruff check . && mypy src
