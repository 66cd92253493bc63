# Two entry points do all the set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
PIP := $(PYTHON) -m pip

.PHONY: install demo test test-fast lint bench

install:
	# CPU torch first: a plain `pip install torch` would pull a multi-GB CUDA build.
	$(PIP) install --quiet torch==2.13.0
	$(PIP) install --quiet -e '.[dev]'
	# MONA (Debian package) checks Spot's automata independently in the tests.
	@command -v mona >/dev/null || { apt-get update -qq && apt-get install -y -qq mona; } \
	  || echo "warning: could not install MONA (apt-get install -y mona); its tests will fail"

demo: install
	$(PYTHON) examples/room_demo.py

# Two processes, one test file at a time each: a file's module fixtures (a local Ray, a
# learned model) stay in one process. About 10 minutes here, against 17 in one process.
# `-p no:benchmark`: pytest-benchmark, where a machine has it, warns under xdist; no test uses it.
test: install
	$(PYTHON) -m pytest -q -n 2 --dist loadfile -p no:benchmark

# The inner loop (about 2.5 minutes here, in one process): no planner processes, no PyBullet, no MONA, no Ray, none of the
# longer end-to-end checks, and no reinstall. `make test` runs everything.
test-fast:
	$(PYTHON) -m pytest -q -m "not slow and not engines and not pybullet and not mona and not ray"

lint:
	ruff check ltl2pddl learners skills tests examples
	mypy

bench: install
	$(PYTHON) examples/bench_learning.py $(if $(IPC),--ipc $(IPC))
