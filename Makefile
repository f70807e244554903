PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast figures bench bench-aba bench-sweep bench-cars bench-decomposition regress clean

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

# the tests without the solves marked slow (under a minute)
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

# docs/figures/ from the shipped configs (the solves go to results/figures/)
figures: $(STAMP)
	mkdir -p results/figures
	rm -rf docs/figures/demo docs/figures/kinematics docs/figures/sweep
	$(BIN)/mltp solve configs/demo.yaml --model aba --nodes 80 --out results/figures/demo_aba.h5 --quiet
	$(BIN)/mltp plot results/figures/demo_aba.h5 -o docs/figures/demo
	$(BIN)/mltp sweep configs/demo.yaml --set car.brakes.balance=0.5:0.7:5 -o results/figures/sweep
	mkdir -p docs/figures/sweep && cp results/figures/sweep/*.png docs/figures/sweep/
	$(BIN)/mltp kinematics cars/fsae.yaml -o docs/figures/kinematics
	$(BIN)/mltp track show tracks/hillclimb.yaml -o docs/figures/hillclimb_track.png
	$(BIN)/mltp solve configs/hillclimb.yaml --model aba --out results/figures/hillclimb_aba.h5 --quiet
	$(BIN)/mltp plot results/figures/hillclimb_aba.h5 -o results/figures/hillclimb
	cp results/figures/hillclimb/tyre_loads.png docs/figures/hillclimb_tyre_loads.png

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_dt.py

bench-aba: $(STAMP)
	$(BIN)/python benchmarks/bench_aba.py

bench-cars: $(STAMP)
	$(BIN)/python benchmarks/bench_cars.py --workers 2 --out results/bench_cars

bench-decomposition: $(STAMP)
	$(BIN)/python benchmarks/bench_decomposition.py configs/demo.yaml --nodes 80

bench-sweep: $(STAMP)
	$(BIN)/python benchmarks/bench_sweep.py

regress: $(STAMP)
	$(BIN)/mltp regress tests/regression/baselines.yaml

clean:
	rm -rf results build *.egg-info
