# Quick start:  make demo   (set-up, then the gallery)      make test   (the whole suite)
# .venv holds the versions in requirements.lock (what CI tests); `make lock` refreshes the lock,
# `make test-latest` / `make test-min` run the suite at the newest allowed / the declared minimum versions.
PY := .venv/bin/python
export XDG_RUNTIME_DIR ?= /tmp
# Extra pytest arguments, e.g. `make test PYTEST_ARGS="tests/test_mesh.py -x"`.
PYTEST_ARGS ?=

.PHONY: setup demo test test-latest test-min lock fuzz bench bench-peers clean

setup:
	@bash tools/setup.sh

demo: setup
	@$(PY) -m chiaroscuro.cli gallery -o gallery

test: setup
	@$(PY) -m pytest -q $(PYTEST_ARGS)

# The suite at the newest versions pyproject.toml allows (a fresh resolve each run, in .venv-latest):
# a breaking release shows up here before a user meets it.
test-latest: setup
	@bash tools/deps.sh latest
	@.venv-latest/bin/python -m pytest -q -p no:cacheprovider $(PYTEST_ARGS)

# The suite with every direct dependency at its declared floor (in .venv-min): the floors stay true.
test-min: setup
	@bash tools/deps.sh min
	@.venv-min/bin/python -m pytest -q -p no:cacheprovider $(PYTEST_ARGS)

# Rewrite requirements.lock at the newest allowed versions; run `make test` before committing it.
lock:
	@bash tools/deps.sh lock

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
