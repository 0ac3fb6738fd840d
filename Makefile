# robustgain: the two commands a new user needs are `make demo` and `make test`.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-$(shell cat pyproject.toml | cksum | cut -d' ' -f1)

BENCH_STAMP := $(VENV)/.bench-$(shell cat pyproject.toml | cksum | cut -d' ' -f1)

.PHONY: demo test lint bench bench-deps clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e ".[plot,dev]"
	rm -f $(VENV)/.installed-* && touch $(STAMP)

demo: $(STAMP)
	$(BIN)/robustgain demo

test: $(STAMP)
	$(BIN)/ruff check .
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/python -m pytest -q -n 2 --nbmake --nbmake-timeout=300 -p no:cacheprovider tests robustgain notebooks

lint: $(STAMP)
	$(BIN)/ruff check .

# the peers of `robustgain bench`: Slycot (ab13md) and SCS, from binary wheels (no Fortran compiler needed)
$(BENCH_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet --only-binary=slycot -e ".[plot,dev,bench]"
	rm -f $(VENV)/.bench-* && touch $(BENCH_STAMP)

bench-deps: $(BENCH_STAMP)

bench: $(BENCH_STAMP)
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/robustgain bench --json benchmarks/results.json

clean:
	rm -rf $(VENV) build *.egg-info
