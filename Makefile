# The two commands a newcomer needs: `make run` and `make test`.
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
SCENARIO ?= scenarios/default.toml
OUT    ?= runs

.PHONY: run test test-slow test-browser bench lint install clean figures

install: $(STAMP)

$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	@# byte-compile the package as a non-editable install would: 40 ms less CPU per run where
	@# PYTHONDONTWRITEBYTECODE keeps Python from caching it (Python still reads .pyc files)
	$(PY) -m compileall -q imu_emulator analysis
	touch $(STAMP)

run: $(STAMP)
	$(VENV)/bin/imu-emulator run $(SCENARIO) --out $(OUT)

test: $(STAMP)
	$(VENV)/bin/pytest -q -n auto -m "not slow and not browser"

test-slow: $(STAMP)
	$(VENV)/bin/pytest -q -m "slow"

test-browser: $(STAMP)
	$(VENV)/bin/pytest -q -m "browser"

bench: $(STAMP)
	@# two benchmarks write the tests' synthetic log (tests/support, not shipped)
	for b in bench/bench_*.py; do PYTHONPATH=tests $(PY) $$b || exit 1; done

# the README's figures from the default scenario (needs chromium: apt-get install -y chromium)
figures: $(STAMP)
	$(PY) scenarios/readme_figures.py --quiet

lint: $(STAMP)
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) runs .pytest_cache
