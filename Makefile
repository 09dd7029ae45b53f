# ffc-cad: the two set-up commands are `make demo` (install + classify a bundled sample with the bundled
# model) and `make test` (install + the whole test suite, FreeCAD included).
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
OUT    ?= out
MODEL_SEED ?= 2026

.PHONY: setup demo test freecad-deps freecad-install model samples bench clean

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test,cluster]'
	touch $@

demo: setup
	mkdir -p $(OUT)
	$(BIN)/ffc classify samples/bracket.step --features samples/bracket.features.json \
	    --report $(OUT)/bracket.report.json --out $(OUT)/bracket.labeled.step

# Debian's FreeCAD and Xvfb for the workbench tests (installed when missing and run as root).
freecad-deps:
	@if ! command -v freecadcmd >/dev/null 2>&1 || ! command -v xvfb-run >/dev/null 2>&1; then \
	    if [ "$$(id -u)" = 0 ]; then \
	        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq freecad xvfb >/dev/null; \
	    else \
	        echo "note: FreeCAD tests will be skipped: run 'sudo apt-get install -y freecad xvfb' to include them"; \
	    fi; \
	fi

test: setup freecad-deps
	$(BIN)/pytest -q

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
	$(BIN)/python benchmarks/pipeline.py && $(BIN)/python benchmarks/batch.py

clean:
	rm -rf $(OUT) build .pytest_cache
