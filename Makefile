# The two commands of the README. Both create .venv and install the package the first time.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed-stamp
export WRT_DRAKE_CACHE ?= $(CURDIR)/.cache/wrt_drake

.PHONY: demo test test-fast install clean

$(STAMP): pyproject.toml
	@test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade pip
	$(VENV)/bin/python -m pip install --quiet -e '.[test]'
	@touch $(STAMP)

install: $(STAMP)

## demo: one simulated episode, headless: the floating BarrettHand feels its way to a grasp of the long box,
## whose pose is known only to 5 cm / 30 deg (RRG-Info, depth 1), and prints each step and the outcome.
demo: $(STAMP)
	$(VENV)/bin/wrt-drake simulate --object box --policy rrg-info --depth 1 --uncertainty high --seed 5

## Both test targets run on every usable core (pytest-xdist; `auto` is this process's CPU affinity, see
## tests/conftest.py). Tests are handed out one at a time, the slow ones first, in the order conftest.py sets
## (--no-loadscope-reorder); an xdist_group (tests sharing a module fixture, or starting process pools) goes to
## one worker. `make test TEST_WORKERS=0` runs them one by one in this process.
TEST_WORKERS ?= auto
PYTEST_PARALLEL := -n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder

## test: the whole test suite (what CI runs), listing its 25 slowest tests at the end.
test: $(STAMP)
	$(VENV)/bin/python -m pytest -q $(PYTEST_PARALLEL) --durations=25

## test-fast: everything but the tests marked slow (closed-loop episodes, Drake runs per object, the notebook,
## the Dask cluster, LCM loopback episodes, and anything over about 5 s), for the everyday loop.
test-fast: $(STAMP)
	$(VENV)/bin/python -m pytest -q $(PYTEST_PARALLEL) -m "not slow"

clean:
	rm -rf $(VENV) .cache .pytest_cache
