# ffc-cad: the two set-up commands are `make demo` (install + classify a bundled sample with the bundled
# model) and `make test` (install + the whole test suite, FreeCAD included).
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
OUT    ?= out
MODEL_SEED ?= 2026

.PHONY: setup demo test test-cq freecad-deps freecad-install model samples bench figures clean

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[build123d,synth,meshes,plots,test,cluster]'
	touch $@

demo: setup
	mkdir -p $(OUT)
	$(BIN)/ffc classify samples/bracket.step --features samples/bracket.features.json \
	    --report $(OUT)/bracket.report.json --out $(OUT)/bracket.labeled.step

# Debian's FreeCAD and Xvfb for the workbench tests, CalculiX for the FE mesh test (installed when missing and run as root).
freecad-deps:
	@if ! command -v freecadcmd >/dev/null 2>&1 || ! command -v xvfb-run >/dev/null 2>&1 || ! command -v ccx >/dev/null 2>&1; then \
	    if [ "$$(id -u)" = 0 ]; then \
	        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq freecad xvfb calculix-ccx >/dev/null; \
	    else \
	        echo "note: FreeCAD tests will be skipped: run 'sudo apt-get install -y freecad xvfb calculix-ccx' to include them"; \
	    fi; \
	fi

test: setup freecad-deps test-cq
	$(BIN)/pytest -q

# ffc-cad in a CadQuery 2.8 venv (.venv-cq: cadquery's OCP 7.9, no build123d); wheels cached in ~/.cache.
test-cq:
	PYTHON=$(PYTHON) bash tests/cadquery_env/run.sh

freecad-install: setup
	bash freecad_workbench/install.sh

# Rebuild the bundled model from generated parts (deterministic: same seed, same file).
model: setup
	rm -rf build/model-data
	$(BIN)/ffc synth build/model-data --preset large --seed $(MODEL_SEED)
	$(BIN)/ffc train build/model-data --out ffc_cad/data/default_model.npz --seed 0

samples: setup
	$(BIN)/python samples/make_samples.py

bench: setup
	$(BIN)/python benchmarks/pipeline.py
	$(BIN)/python benchmarks/femesh.py
	$(BIN)/python benchmarks/size_sweep.py --out docs/benchmarks/size_sweep
	$(BIN)/python benchmarks/batch.py

# Every number in the README's evaluation, generalisation and benchmark tables: writes docs/evaluation,
# docs/benchmarks and the tables in README.md (long: see README, "Evaluation"; not part of `make test`).
figures: setup
	FFC_WORKERS=$${FFC_WORKERS:-2} $(BIN)/python benchmarks/figures.py

clean:
	rm -rf $(OUT) build .pytest_cache
