# reachflow: every target sets itself up; `make demo` and `make test` work on a fresh clone.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
PLUGINS := $(wildcard plugins/*/pyproject.toml)
PIP_INSTALL := $(BIN)/python -m pip install --quiet --disable-pip-version-check
DEMO_OUT := out/demo
DEMO_WORKCELL := workcells/demo.yaml
DEMO_SESSION := workcells/demo-session.csv

.PHONY: install test lint pytest demo bench clean

install: $(STAMP)

# Plugins with extras their tests need (mediapipe's; zenoh's playwright, which drives
# Debian's chromium from its system-deps.sh, never a browser of its own); the rest plain.
TEST_EXTRA_PLUGINS := plugins/mediapipe/ plugins/zenoh/
PLAIN_PLUGINS := $(filter-out $(TEST_EXTRA_PLUGINS),$(dir $(PLUGINS)))

SYSTEM_DEPS := $(wildcard plugins/*/system-deps.sh)

# 1. Debian packages a plugin needs (its system-deps.sh): libfreenect to build the kinect
#    binding and fakenect for its tests; Xvfb and Mesa to test pybullet's window;
#    chromium to test the zenoh monitor's page.
# 2. The core and every plugin, editable. 3. mediapipe without its declared deps: its
#    opencv-contrib-python would replace the headless cv2 and needs libGL, and jax serves
#    only its LLM tools (plugins/mediapipe/README.md).
$(STAMP): pyproject.toml $(PLUGINS) $(SYSTEM_DEPS) tools/apt-ensure.sh
	for script in $(SYSTEM_DEPS); do PYTHON=$(PYTHON) $$script || exit 1; done
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(PIP_INSTALL) --upgrade pip setuptools wheel
	$(PIP_INSTALL) -e '.[test]' $(foreach p,$(PLAIN_PLUGINS),-e ./$(p)) \
		$(foreach p,$(TEST_EXTRA_PLUGINS),-e './$(p)[test]')
	$(PIP_INSTALL) --no-deps mediapipe==0.10.14
	touch $(STAMP)

lint: install
	$(BIN)/ruff check .

pytest: install
	$(BIN)/python -m pytest -q

test: lint pytest

demo: install
	@mkdir -p $(DEMO_OUT) out/sim
	$(BIN)/reachflow run workcells/quality-control-sim.yaml --compare --fresh --events out/sim/events.jsonl
	$(BIN)/reachflow simulate $(DEMO_WORKCELL) --out $(DEMO_SESSION) --reaches 80 --seed 7 --force
	$(BIN)/reachflow run $(DEMO_WORKCELL) --compare --fresh --events $(DEMO_OUT)/events.jsonl
	$(BIN)/reachflow eval $(DEMO_WORKCELL)
	@echo "timelines: out/sim/timeline.png $(DEMO_OUT)/timeline.png"

bench: install
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache
