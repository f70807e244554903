PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench bench-aba bench-sweep bench-cars regress clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	mkdir -p results
	$(BIN)/mltp solve configs/demo.yaml --out results/demo.h5

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_dt.py

bench-aba: $(STAMP)
	$(BIN)/python benchmarks/bench_aba.py

bench-cars: $(STAMP)
	$(BIN)/python benchmarks/bench_cars.py --workers 2 --out results/bench_cars

bench-sweep: $(STAMP)
	$(BIN)/python benchmarks/bench_sweep.py

regress: $(STAMP)
	$(BIN)/mltp regress tests/regression/baselines.yaml

clean:
	rm -rf results build *.egg-info
