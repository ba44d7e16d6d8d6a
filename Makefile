# rascal-nav: `make run` runs the main job, `make test` runs every test.
SHELL := /bin/bash
.DEFAULT_GOAL := help

VENV ?= .venv
PY := $(VENV)/bin/python
DEPS_STAMP := $(VENV)/.deps-installed
EXT_STAMP := $(VENV)/.extension-built
RUST_SOURCES := $(shell find crates -name '*.rs' -o -name 'Cargo.toml') Cargo.toml Cargo.lock pyproject.toml

.PHONY: help build run evaluate faults ros2-mission test test-rust test-python browser bench lint clean

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-12s %s\n", $$1, $$2}'

$(PY):
	python3 -m venv $(VENV)

$(DEPS_STAMP): requirements-dev.txt | $(PY)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements-dev.txt
	touch $@

$(EXT_STAMP): $(DEPS_STAMP) $(RUST_SOURCES)
	VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/maturin develop --release --quiet
	touch $@

build: $(EXT_STAMP) ## create .venv, install pinned dependencies, build the extension (release)

run: build ## the main job: a 10-minute autonomous mission on the rock yard -> runs/<name>/
	$(VENV)/bin/rascal run --scenario rockyard --seed 1 --duration 600

evaluate: build ## issue 6's check: 20 audited 10-minute missions per scenario -> runs/evaluation/
	$(VENV)/bin/rascal evaluate --seeds 20 --duration 600 --out runs/evaluation

faults: build ## every simulated fault on every scenario (campaigns/faults.toml) -> runs/faults/
	$(VENV)/bin/rascal evaluate campaigns/faults.toml --out runs/faults

ros2-mission: build ## a 90 s mission across two processes over ROS 2 DDS (loopback), audited -> runs/ros2-mission/
	$(VENV)/bin/rascal ros2-mission --scenario rockyard --seed 1 --duration 90 --rate 4 --out runs/ros2-mission --force

test: build test-rust test-python ## every test, Rust and Python

test-rust:
	cargo test --release --workspace --exclude rascal-py --quiet

# The ground station's page is tested in Debian's chromium (tests/test_station_page.py):
# installed when missing; without it (no apt, no root) those tests skip and say so.
browser:
	@command -v chromium >/dev/null && command -v chromedriver >/dev/null || \
	  (export DEBIAN_FRONTEND=noninteractive; apt-get install -y -qq chromium chromium-driver >/dev/null 2>&1 || \
	   (apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq chromium chromium-driver >/dev/null 2>&1)) || \
	  echo "make: chromium could not be installed: the web page's tests will skip"

test-python: build browser
	$(PY) -m pytest -q

bench: build ## benchmarks: planner, simulator, localization, mapping, control, missions
	cargo bench -p rascal-planning --bench astar -- --quiet
	$(PY) benches/planners.py
	cargo bench -p rascal-sim --bench sim_speed -- 3600
	$(PY) benches/localization.py
	$(PY) benches/standstill.py
	$(PY) benches/upf.py
	cargo bench -p rascal-mapping --bench mapping -- --quiet
	$(PY) benches/mapping.py
	cargo bench -p rascal-control --bench control -- --quiet
	$(PY) benches/missions.py --seeds 3 --duration 600
	$(PY) benches/campaigns.py --missions 10 --duration 120
	$(PY) benches/recording.py
	$(PY) benches/ros2.py --duration 45 --rates 1 2 4 8
	$(PY) benches/station.py --duration 60 --rate 5

lint: build ## rustfmt, clippy, ruff
	cargo fmt --all --check
	cargo clippy --workspace --all-targets --release -- -D warnings
	$(VENV)/bin/ruff check python tests benches scripts
	$(VENV)/bin/ruff format --check python tests benches scripts

clean: ## remove build outputs (keeps .venv)
	cargo clean
	rm -f $(EXT_STAMP)
