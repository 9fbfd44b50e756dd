# The two commands of the README. Both create .venv and install the package the first time.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed-stamp
export WRT_DRAKE_CACHE ?= $(CURDIR)/.cache/wrt_drake

.PHONY: demo test install clean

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

## test: the whole test suite.
test: $(STAMP)
	$(VENV)/bin/python -m pytest -q

clean:
	rm -rf $(VENV) .cache .pytest_cache
