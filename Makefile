# Two entry points: `make demo` and `make test`; each builds .venv from nothing.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test bench reproduce gait-maps venv clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/bike-pin demo --out out/demo

test: $(STAMP)
	$(PY) -m pytest -q -ra

bench: $(STAMP)
	$(PY) benchmarks/run.py

reproduce: $(STAMP)
	$(VENV)/bin/bike-pin reproduce --out docs --readme README.md

gait-maps: $(STAMP)
	$(VENV)/bin/bike-pin gait-maps --out docs --resolution 20

clean:
	rm -rf $(VENV) out build *.egg-info
