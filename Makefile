# Two entry points: `make demo` and `make test`; each builds .venv from nothing.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# the docs extra (Sphinx & co.): `make docs` and the site test of `make test` need it
DOCS_STAMP := $(VENV)/.installed-docs

.PHONY: demo test check lint bench reproduce dissipation gait-maps optimal-gait steady-gaits venv backend docs clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/bike-pin demo --out out/demo

# the compiled backend of both presets (built once into ~/.cache/bike_pin or $BIKE_PIN_CACHE_DIR;
# minutes the first time, a no-op after): a build failure stops here instead of a numpy fallback
backend: $(STAMP)
	$(PY) -W ignore -c "import bike_pin; [bike_pin.build_model(p, backend='compiled') for p in ('seed', 'meijaard2007')]"

# style: ruff's checks (pyproject.toml [tool.ruff]) on the whole tree
lint: $(STAMP)
	$(VENV)/bin/ruff check .

# pytest workers (pytest-xdist; one test module per worker at a time, so a module's shared fixture, one
# cluster or one optimization, is built once); 0 runs the suite in this process
TEST_WORKERS ?= 2
PYTEST := $(PY) -m pytest -q -ra -n $(TEST_WORKERS) --dist loadfile

# the suite on the default (compiled) backend, then the tests whose physics differs by backend
# (marker `backend`) again on the numpy reference; the docs are generated on the default backend
test: lint backend $(DOCS_STAMP)
	$(PYTEST) --durations=15
	BIKE_PIN_BACKEND=numpy $(PYTEST) -m backend

# the fast tier (no test marked `slow`): under two minutes once the backend is built
check: lint backend
	$(PYTEST) -m "not slow"

bench: backend
	$(PY) benchmarks/run.py

reproduce: $(STAMP)
	$(VENV)/bin/bike-pin reproduce --out docs --readme README.md
	$(VENV)/bin/bike-pin compare-bicycles --out docs

# docs/dissipation.md: the resistance model (its equations from the docstrings), coasting against the closed
# form, the losses and contact forces of the seed's propulsion on road (about 20 s)
dissipation: backend
	$(PY) -m bike_pin.reports.dissipation --out docs

gait-maps: $(STAMP)
	$(VENV)/bin/bike-pin gait-maps --out docs --resolution 20 \
		--real-params bicycleparameters:Browser+Jason --bp-data tests/data/bicycleparameters --lean-rider

# docs/steady_gaits.md: the cruise scenario's steady-speed maps, scaling lines, design lines and the start from
# rest, for the seed and the leaning Browser+Jason, on road (its build time is in the page)
steady-gaits: backend
	$(VENV)/bin/bike-pin steady-docs --out docs \
		--real-params bicycleparameters:Browser+Jason --bp-data tests/data/bicycleparameters --lean-rider

# docs/optimal_gait.md: the optimal gait at two torque-limit settings (~10 min on 2 cores)
optimal-gait: backend
	$(VENV)/bin/bike-pin optimize-docs --out docs

# the site (Sphinx, numpydoc, sphinx-gallery; offline) into docs/_build/html, warnings as errors; the
# gallery's examples run inside the build, so a broken example fails it
$(DOCS_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e '.[dev,docs]'
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP) backend
	$(PY) -m sphinx -b html -W --keep-going -q docs docs/_build/html
	@echo "site: docs/_build/html/index.html"

clean:
	rm -rf $(VENV) out build *.egg-info docs/_build docs/site/api docs/site/gallery docs/site/cli.md docs/site/performance.md
