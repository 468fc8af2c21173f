# drake_mon: `make demo` runs the paper mission, `make test` runs the whole suite.
# Each target creates .venv when it is missing and installs the package into it.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
OUT ?= out/paper_3uav

.PHONY: demo test docs notebooks notebook bench mutation clean venv system-deps

# Debian packages the test suite uses: Graphviz (diagram pictures), Chromium and its driver
# (the offline replay seen in a real browser). Installed when missing and apt-get is usable
# (root, as on CI); elsewhere the tests that need them say so and skip. On CI (DRAKE_MON_CI
# set, as .ci/run does) a package that cannot be installed fails the target instead.
APT_PACKAGES := graphviz
system-deps:
	@bash tests/install_chromium.sh
	@if ! command -v dot >/dev/null 2>&1; then \
	  if command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(APT_PACKAGES)) \
	      || echo "warning: could not install $(APT_PACKAGES)"; \
	  else echo "warning: $(APT_PACKAGES) missing and apt-get unavailable"; fi; \
	fi
	@if [ -n "$${DRAKE_MON_CI:-}" ] && [ "$${DRAKE_MON_CI}" != 0 ] && ! command -v dot >/dev/null 2>&1; then \
	  echo "error: DRAKE_MON_CI is set and Graphviz 'dot' is missing" >&2; exit 1; fi

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip

$(VENV)/.installed: $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -e .
	touch $@

$(VENV)/.installed-test: $(VENV)/.installed
	$(BIN)/python -m pip install -e ".[test]"
	touch $@

$(VENV)/.installed-docs: $(VENV)/.installed
	$(BIN)/python -m pip install -e ".[docs]"
	touch $@

$(VENV)/.installed-notebooks: $(VENV)/.installed
	$(BIN)/python -m pip install -e ".[notebooks]"
	touch $@

$(VENV)/.installed-mutation: $(VENV)/.installed-test
	$(BIN)/python -m pip install -e ".[mutation]"
	touch $@

$(VENV)/.installed-bench: $(VENV)/.installed
	$(BIN)/python -m pip install -e ".[bench,campaign]"
	touch $@

venv: $(VENV)/.installed

demo: $(VENV)/.installed
	$(BIN)/drake-mon run diagrams/paper_3uav.yaml -o $(OUT)
	@echo "figures and logs in $(OUT)/"

test: $(VENV)/.installed-test system-deps
	MPLBACKEND=Agg $(BIN)/python -m pytest -q

# The API reference from the docstrings (pdoc), every warning an error: out/api/index.html.
# tests/test_docs.py builds it too, so `make test` (and CI) fails on a broken docstring.
docs: $(VENV)/.installed-docs
	$(BIN)/python docs/build_api.py out/api

# JupyterLab on notebooks/ (the `notebooks` extra). As root (a container) it needs
# --allow-root; on Linux without a display it opens no browser (open the URL it prints).
# JUPYTER_ARGS adds options: `make notebooks JUPYTER_ARGS=--ip=0.0.0.0` to reach it from
# outside a container.
JUPYTER_ARGS ?=
notebooks: $(VENV)/.installed-notebooks
	$(BIN)/jupyter lab notebooks/ $$([ "$$(id -u)" = 0 ] && echo --allow-root) \
	  $$([ "$$(uname)" = Linux ] && [ -z "$${DISPLAY:-}$${WAYLAND_DISPLAY:-}" ] && echo --no-browser) \
	  $(JUPYTER_ARGS)

# One notebook headless (NB: its name), with its outputs written to notebooks/out/NB.ipynb
# (untracked; the stored notebook stays as it is): `make notebook NB=02_verification`.
NB ?= 01_paper_reproduction
notebook: $(VENV)/.installed-notebooks
	mkdir -p notebooks/out
	$(BIN)/jupyter execute notebooks/$(NB).ipynb --output=out/$(NB)
	@echo "executed notebook in notebooks/out/$(NB).ipynb"

bench: $(VENV)/.installed-bench
	$(BIN)/python benchmarks/bench_planner.py

# Mutation testing (mutmut) of the laws, the planner's rows and check, the metrics and
# Theorem 1, each module group against its own fast tests: out/mutation/results.json and a
# table of scores and survivors (benchmarks/MUTATION.md). Not part of `make test`: 40 min to
# 3 h on two shared cores (5479 mutants). GROUPS="check systems" runs some of the groups.
mutation: $(VENV)/.installed-mutation
	$(BIN)/python benchmarks/mutation.py $(GROUPS)

clean:
	rm -rf $(VENV) out
