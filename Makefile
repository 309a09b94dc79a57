# Quick start: `make demo` (set up + run the main job) and `make test` (set up + run the tests).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
export MUJOCO_GL ?= egl

.PHONY: demo test test-slow bench lint clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e ".[dev]"
	touch $(STAMP)

demo: $(STAMP)
	$(PY) -m srl_gym.demo --out runs/demo

test: $(STAMP)
	$(PY) -m pytest -q

test-slow: $(STAMP)
	$(PY) -m pytest -q -m slow

bench: $(STAMP)
	$(PY) bench/kinematics.py
	$(PY) bench/static_metrics.py
	$(PY) bench/optimizers.py
	$(PY) bench/env_throughput.py
	$(PY) bench/scripted_controllers.py
	$(PY) bench/bilevel.py

lint: $(STAMP)
	$(VENV)/bin/ruff check srl_gym agents design_loop tests bench

clean:
	rm -rf $(VENV) runs build *.egg-info
