# Set-up and everyday targets. `make demo` and `make test` work on a fresh machine.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup demo test test-slow fuzz bench bench-planning model model-gnn model-original lint clean

setup: $(STAMP)

# torch goes in first, pinned: a looser request would pull a multi-GB CUDA build.
$(STAMP): pyproject.toml
	@if ! ldconfig -p | grep -q 'libusb-1.0.so.0'; then \
		echo "installing libusb-1.0-0 (needed by open3d, the [sensors] extra)"; \
		apt-get update -qq && apt-get install -y -qq libusb-1.0-0; \
	fi
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q torch==2.13.0
	@# open3d-cpu (the [sensors] extra on Linux x86_64) and open3d share one folder:
	@# a venv that has the CUDA build gets it replaced, never both.
	@if [ "$$(uname -sm)" = "Linux x86_64" ] && $(BIN)/pip show -q open3d >/dev/null 2>&1; then \
		$(BIN)/pip uninstall -y -q open3d; \
	fi
	$(BIN)/pip install -q -e '.[sim,sensors,dev,cluster]'
	touch $(STAMP)

demo: setup
	$(BIN)/neurosym check examples/shelf/scene.npz examples/shelf/expect.g
	$(BIN)/neurosym solve examples/shelf/scene.npz examples/shelf/goal.g --execute

test: setup
	$(BIN)/pytest -q

test-slow: setup
	$(BIN)/pytest -q -m slow

# The fuzz tests with fifty times the examples `make test` runs (profiles in tests/conftest.py).
fuzz: setup
	HYPOTHESIS_PROFILE=fuzz $(BIN)/pytest -q tests/fuzz tests/test_scene_fuzz.py

bench: setup
	$(BIN)/python benchmarks/skill_tracking.py
	$(BIN)/python benchmarks/successor_throughput.py
	$(BIN)/python benchmarks/planner_successor.py
	$(BIN)/python benchmarks/memory_occlusion.py

# The paper's Table I for every successor and planner, closed loop and object memory, on one
# fresh task set (seed 2); e.g. make bench-planning BENCH_PLANNING_ARGS="--k 1,2,3 --n 4".
bench-planning: setup
	$(BIN)/python benchmarks/planning.py $(BENCH_PLANNING_ARGS)

# Reproduce the shipped default model from nothing (71 min on 2 cores, measured): collect
# diverse, noisy worlds, train, copy.  The worlds: the original and procedural furniture
# except proc_desk (held out), the `train` camera range (half the original camera, half an
# orbiting head or wrist camera), the extended library's training objects, the noisy sensor.
# Validation is a seeded share of the training episodes, so nothing held out is ever seen.
MODEL_JSON := {"width": 128, "point_width": 64, "encoder_layers": 3}
TRAIN_ENVS := shelf,table,drawer,proc_shelf,proc_cabinet,proc_table,proc_boards
DIVERSE := --episodes 3000 --steps 4 --out data/diverse --workers 2 --seed 0 --camera train \
	--library extended --objects train --heldout-family proc_desk --noise
# The eRDTransformer trains alone on both cores: 36 epochs (about 90 s each), the learning
# rate's cosine run to its end. The eRD-GNN baseline keeps the settings that made
# benchmarks/models/gnn_diverse (trained beside the first diverse model, one thread each).
TRAIN_ERDT := --epochs 36 --patience 8 --val-fraction 0.15 --threads 2 --time-limit 4200
TRAIN := --epochs 40 --patience 5 --val-fraction 0.15 --threads 1 --time-limit 2400
model: setup
	$(BIN)/neurosym collect --env $(TRAIN_ENVS) $(DIVERSE)
	$(BIN)/neurosym train --data data/diverse --arch erdt --out runs/erdt_diverse $(TRAIN_ERDT) \
		--model-json '$(MODEL_JSON)'
	mkdir -p neurosym/models/default
	cp runs/erdt_diverse/config.json runs/erdt_diverse/model.safetensors \
		runs/erdt_diverse/metrics.json neurosym/models/default/

# The eRD-GNN baseline on the same worlds (benchmarks/models/gnn_diverse).
model-gnn: setup
	$(BIN)/neurosym collect --env $(TRAIN_ENVS) $(DIVERSE)
	$(BIN)/neurosym train --data data/diverse --arch gnn --out runs/gnn_diverse $(TRAIN)
	mkdir -p benchmarks/models/gnn_diverse
	cp runs/gnn_diverse/config.json runs/gnn_diverse/model.safetensors \
		runs/gnn_diverse/metrics.json benchmarks/models/gnn_diverse/

# The first shipped model (benchmarks/models/erdt_original): clean renders of the original
# three families from the original camera, for comparison in benchmarks/.
model-original: setup
	$(BIN)/neurosym collect --env shelf,table,drawer --episodes 5000 --steps 4 \
		--out data/default --workers 2 --seed 0 --no-noise
	$(BIN)/neurosym train --data data/default --arch erdt --out runs/erdt --epochs 10 \
		--patience 3 --threads 1 --model-json '$(MODEL_JSON)' --time-limit 2700
	mkdir -p benchmarks/models/erdt_original
	cp runs/erdt/config.json runs/erdt/model.safetensors runs/erdt/metrics.json \
		benchmarks/models/erdt_original/

lint: setup
	$(BIN)/ruff check neurosym tests benchmarks

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis
