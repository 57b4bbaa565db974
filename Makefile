# hlc developer entry points.
#   make test     bootstrap (once), then run the whole pytest suite (tests/)
#   make demo     bootstrap (once), then run $(DEMO)
#   make bootstrap / make sundials / make bench-sundials / make clean / make distclean
# The bootstrap (scripts/bootstrap.sh) installs missing apt packages, creates .venv/, builds
# or finds SUNDIALS and unpacks the 7.x headers for the compatibility test; its stamp is redone
# when pyproject.toml or the scripts change.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.bootstrap.stamp
PYTEST_ARGS ?=
DEMO ?= $(VENV)/bin/hlc campaign run examples/campaigns/seed.toml -o out/seed.campaign

.PHONY: all bootstrap test demo sundials bench-sundials clean distclean

all: test

$(STAMP): pyproject.toml scripts/bootstrap.sh scripts/sundials.sh scripts/apt_private_sources.py
	bash scripts/bootstrap.sh
	@touch $@

bootstrap: $(STAMP)

test: $(STAMP)
	$(PY) -m pytest $(PYTEST_ARGS)

demo: $(STAMP)
	$(DEMO)

# Re-run the SUNDIALS step only (e.g. HLC_SUNDIALS=debian-dev make sundials).
sundials: $(STAMP)
	bash scripts/sundials.sh --out $(VENV)

# Release build vs Debian's -O0 libsundials-dev on the chain model (numbers for runtime/README.md).
bench-sundials: $(STAMP)
	bash scripts/sundials_bench.sh

clean:
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
	rm -rf .pytest_cache

# Also removes the venv (the per-machine SUNDIALS cache in ~/.cache/hlc stays).
distclean: clean
	rm -rf $(VENV)
