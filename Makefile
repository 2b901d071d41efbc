# Set-up and everyday targets. `make demo` and `make test` work on a fresh machine.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup demo test test-slow bench bench-planning lint clean

setup: $(STAMP)

# torch goes in first, pinned: a looser request would pull a multi-GB CUDA build.
$(STAMP): pyproject.toml
	@if ! ldconfig -p | grep -q 'libusb-1.0.so.0'; then \
		echo "installing libusb-1.0-0 (needed by open3d)"; \
		apt-get update -qq && apt-get install -y -qq libusb-1.0-0; \
	fi
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e '.[dev]'
	touch $(STAMP)

demo: setup
	$(BIN)/neurosym check examples/shelf/scene.npz examples/shelf/expect.g

test: setup
	$(BIN)/pytest -q

test-slow: setup
	$(BIN)/pytest -q -m slow

bench: setup
	$(BIN)/python benchmarks/skill_tracking.py
	$(BIN)/python benchmarks/successor_throughput.py

lint: setup
	$(BIN)/ruff check neurosym tests benchmarks

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis
