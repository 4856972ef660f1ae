# Two commands set everything up on a fresh machine:
#   make demo   -> .venv, the package, and the paper's example (figures in ./out)
#   make test   -> .venv, the test extras, and the whole (fast) test suite
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
OUT    ?= out

.PHONY: demo test test-slow test-cpu lint docs bench compare readme clean clean-cache

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-test: $(VENV)/.installed
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

demo: $(VENV)/.installed
	MPLBACKEND=Agg $(PY) -m adaptive_nn_control reproduce --out $(OUT)

# on every core (pytest-xdist); the compiled code is built once before the workers start
test: $(VENV)/.installed-test
	MPLBACKEND=Agg $(PY) -m pytest -q -n auto

$(VENV)/.installed-lint: $(VENV)/.installed
	$(PY) -m pip install --quiet -e '.[lint]'
	touch $@

# the layers of pyproject.toml's [tool.importlinter] (rooms, floors, no circles)
lint: $(VENV)/.installed-lint
	$(VENV)/bin/lint-imports

$(VENV)/.installed-docs: $(VENV)/.installed
	$(PY) -m pip install --quiet -e '.[docs]'
	touch $@

# the documentation site, HTML in $(OUT)/docs; every warning is an error
docs: $(VENV)/.installed-docs
	MPLBACKEND=Agg $(PY) -m sphinx -W --keep-going -q -b html docs $(OUT)/docs

test-slow: $(VENV)/.installed-test
	MPLBACKEND=Agg $(PY) -m pytest -q -n auto -m slow

# results that must not depend on the CPU: the compiled engine's bits on the generic, Haswell
# and host CPU kinds, then a fast part of the suite compiled for a generic CPU (own cache)
test-cpu: $(VENV)/.installed-test
	MPLBACKEND=Agg $(PY) -m pytest -q -m cpu
	MPLBACKEND=Agg NUMBA_CPU_NAME=generic NUMBA_CACHE_DIR=$(VENV)/numba-cache-generic \
		$(PY) -m pytest -q -n auto tests/test_kernel.py tests/test_engine.py \
		tests/test_sampled.py tests/test_sliding_share.py

bench: $(VENV)/.installed
	MPLBACKEND=Agg $(PY) -m adaptive_nn_control bench --json docs/results/bench.json

# the effort-matched comparison of every study (about 1.5 minutes on 2 cores),
# its compact result committed in docs/results/, then the generated tables from it
compare: $(VENV)/.installed
	MPLBACKEND=Agg $(PY) -m adaptive_nn_control compare --out $(OUT)/compare \
		--json docs/results/compare.json
	$(PY) -m adaptive_nn_control readme

readme: $(VENV)/.installed
	$(PY) -m adaptive_nn_control readme

# numba keys a cached function on its own file only: after editing the kernel,
# drop the compiled code so nothing stale is loaded
clean-cache:
	find src/adaptive_nn_control -name '*.nbi' -delete -o -name '*.nbc' -delete

clean: clean-cache
	rm -rf $(VENV) $(OUT) .pytest_cache build src/*.egg-info docs/generated docs/gallery docs/_gallery_figures docs/sg_execution_times.rst
