# aotkit: two commands on a fresh machine.
#   make demo   -- build .venv, install aotkit, run the main job on the bundled data
#   make test   -- build .venv with the test extra, run the whole test suite
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
OUT    ?= demo-out

.PHONY: demo test venv venv-test clean datasets bench

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

venv: $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .

venv-test: $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'

demo: venv
	$(BIN)/python scripts/demo.py --out $(OUT)

test: venv-test
	$(BIN)/python -m pytest -q

datasets: venv
	$(BIN)/python scripts/make_datasets.py

bench: venv
	$(BIN)/python scripts/bench_fit.py

clean:
	rm -rf $(VENV) $(OUT) build *.egg-info
