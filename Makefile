# Two entry points do all the set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
PIP := $(PYTHON) -m pip

.PHONY: install demo test lint bench

install:
	# CPU torch first: a plain `pip install torch` would pull a multi-GB CUDA build.
	$(PIP) install --quiet torch==2.13.0
	$(PIP) install --quiet -e '.[dev]'

demo: install
	$(PYTHON) examples/room_demo.py

test: install
	$(PYTHON) -m pytest -q

lint:
	ruff check ltl2pddl learners skills tests examples
	mypy

bench: install
	$(PYTHON) examples/bench_learning.py
