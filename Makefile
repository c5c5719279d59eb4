# cuelearn: `make demo` and `make test` do all the set-up on a fresh machine.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
STAMP := $(VENV)/.installed

.PHONY: venv demo test bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	# torch first, pinned: it takes the CPU build; an unpinned torch pulls a CUDA build.
	$(PIP) install -q torch==2.13.0
	$(PIP) install -q -e ".[test]"
	# setuptools' editable wheels carry no data files: put the Gymnasium
	# registration hook (see src/cuelearn/_gymnasium_plugin.py) in place by hand
	$(PY) -c "import shutil, sysconfig; shutil.copy('src/cuelearn-gymnasium.pth', sysconfig.get_path('purelib'))"
	# compile the simulator now, once (numba caches it on disk), not on the first command
	$(PY) -c "from cuelearn.physics import warm_cache; warm_cache()"
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/cuelearn demo

test: $(STAMP)
	$(PY) -m pytest -q -n 2 tests

bench: $(STAMP)
	bash bench/run_all.sh

clean:
	rm -rf $(VENV) build dist src/*.egg-info .pytest_cache
