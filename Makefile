# The two commands: `make demo` (the main job) and `make test`. Both create .venv on first use.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

.PHONY: demo test test-all lint bench env clean

$(STAMP): pyproject.toml scripts/setup-env
	bash scripts/setup-env

env: $(STAMP)

# Main job: one closed-loop grasp of the orange pipe in coastal water on the default scene: the stereo pair
# rendered at 10 Hz, the tracker in a `maris serve` process over loopback, the TPC mission and the dynamic
# control layer in MuJoCo physics -> out/grasp/summary.json, report.md, trial_000.mp4. Then the scene's
# contact sheet in every water class.
demo: $(STAMP)
	$(VENV)/bin/maris grasp --default-scene --water coastal --seed 0 --video --out out/grasp
	$(VENV)/bin/maris render --contact-sheet --out out/contact_sheet.png

# The code's style (ruff) and its layers (import-linter's contracts); both configured in pyproject.toml.
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/lint-imports

# CI's test run: the lint, then everything but tests marked slow, on both cores.
test: lint
	$(PY) -m pytest -m "not slow" -n 2 -q

test-all: lint
	$(PY) -m pytest -n 2 -q

# Measured figures, written to docs/benchmarks.md with the command and the machine.
bench: $(STAMP)
	$(VENV)/bin/maris bench --out docs/benchmarks.md

clean:
	rm -rf out .pytest_cache
