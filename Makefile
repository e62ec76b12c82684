# meltburn: `make demo` and `make test` work on a fresh clone with nothing else.
#
# One virtual environment (.venv) holds the Python side; the extension is built in
# release mode by maturin, and the Rust tests run in the same profile and with the
# same features (the bindings crate is in their workspace, the criterion benches
# are not) so every dependency compiles once. `--tests` builds the libraries' unit
# tests and one integration test binary per crate, not the examples.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.meltburn-installed
RUST_SOURCES := $(shell find crates -name '*.rs' -o -name Cargo.toml) Cargo.toml Cargo.lock
PY_SOURCES   := $(shell find python -name '*.py' -o -name '*.pyi') pyproject.toml

.PHONY: all install demo test test-rust test-python validate blender bench lint fmt clean

all: test

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# Builds the extension (release) and installs meltburn with its dependencies.
$(STAMP): $(PY) $(RUST_SOURCES) $(PY_SOURCES)
	$(PY) -m pip install --quiet maturin
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/meltburn demo --out out/demo

test: test-rust test-python

test-rust: $(STAMP)
	cargo test --release --workspace --exclude meltburn-bench --tests

# The Python tests in TEST_WORKERS processes (pytest-xdist): a test's
# simulation keeps both cores busy only part of the time, and two at once
# take about two thirds of the time one after the other does (537 s against
# 777 s on 2 cores, the same hour). The Ray tests start a cluster of their
# own, once, after the rest.
TEST_WORKERS ?= 2
test-python: $(STAMP)
	$(PY) -m pytest -q -n $(TEST_WORKERS) -m 'not validate and not ray_cluster'
	$(PY) -m pytest -q -m ray_cluster

# The slow validation suite, at published resolutions (and the USD stage as
# Blender imports it, where Blender's bpy can be installed).
validate: $(STAMP)
	$(MAKE) blender || echo "validate: Blender's bpy not installed; its USD import test will skip"
	cargo test --release --workspace --exclude meltburn-bench --tests -- --ignored --nocapture
	$(PY) -m pytest -q -m validate

# Blender 4.2 LTS as a Python module (its USD importer; Debian's Blender has no
# USD), in a virtual environment of its own: `tests/test_usd_blender.py`.
BLENDER_VENV := .venv-blender
blender: $(BLENDER_VENV)/.bpy-installed

$(BLENDER_VENV)/.bpy-installed:
	$(PYTHON) -m venv $(BLENDER_VENV)
	$(BLENDER_VENV)/bin/python -m pip install --quiet "bpy>=4.2,<4.3"
	touch $@

bench: $(STAMP)
	$(PY) benches/plume.py
	$(PY) benches/pressure.py
	$(PY) benches/dam_break.py
	$(PY) benches/fire.py
	$(PY) benches/material.py

lint: $(STAMP)
	cargo fmt --all -- --check
	cargo clippy --release --workspace --all-targets -- -D warnings
	$(VENV)/bin/ruff check python tests benches examples
	$(VENV)/bin/ruff format --check python tests benches examples

fmt: $(STAMP)
	cargo fmt --all
	$(VENV)/bin/ruff format python tests benches examples

clean:
	rm -rf $(VENV) $(BLENDER_VENV) target out
