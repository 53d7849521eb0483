# Quick start:  make demo   (set-up, then the gallery)      make test   (the whole suite)
PY := .venv/bin/python
export XDG_RUNTIME_DIR ?= /tmp

.PHONY: setup demo test bench bench-peers clean

setup:
	@bash tools/setup.sh

demo: setup
	@$(PY) -m chiaroscuro.cli gallery -o gallery

test: setup
	@$(PY) -m pytest -q

# The OpenSCAD reader's fuzz test for FUZZ_SECONDS (default 600): every input must give a model or a located error.
fuzz: setup
	@CHIAROSCURO_FUZZ_SECONDS=$${FUZZ_SECONDS:-600} $(PY) -m pytest -q -s -p no:cacheprovider tests/csg/test_openscad_fuzz.py -k longer

bench: setup
	@$(PY) -m chiaroscuro.cli bench

bench-peers: setup
	@EXTRAS=test,peers bash tools/setup.sh
	@bash benchmarks/peers/setup.sh
	@$(PY) benchmarks/peers/run.py
	@$(PY) benchmarks/peers/run.py --shadows

clean:
	rm -rf gallery .pytest_cache
