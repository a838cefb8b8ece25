# The two commands: `make demo` (the main job) and `make test`. Both create .venv on first use.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

.PHONY: demo test test-all bench env clean

$(STAMP): pyproject.toml scripts/setup-env
	bash scripts/setup-env

env: $(STAMP)

# Main job (until the closed loop exists): the default scene in every water class, one contact sheet;
# then the tracker, from nothing, over an approach to the pipe in coastal water, as a video.
demo: $(STAMP)
	$(VENV)/bin/maris render --contact-sheet --out out/contact_sheet.png
	$(VENV)/bin/maris dataset generate demo --out out/demo_dataset
	$(VENV)/bin/maris track out/demo_dataset --scene 0 --video out/track_demo.mp4

# CI's test run: everything but tests marked slow, on both cores.
test: $(STAMP)
	$(PY) -m pytest -m "not slow" -n 2 -q

test-all: $(STAMP)
	$(PY) -m pytest -n 2 -q

# Measured figures, written to docs/benchmarks.md with the command and the machine.
bench: $(STAMP)
	$(VENV)/bin/maris bench --out docs/benchmarks.md

clean:
	rm -rf out .pytest_cache
