# The two commands a newcomer needs: `make run` and `make test`.
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
NATIVE := imu_emulator/flight/_native_steps.so
SCENARIO ?= scenarios/default.toml
OUT    ?= runs

.PHONY: run test test-slow test-browser bench lint install clean figures

install: $(STAMP) $(NATIVE)

$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	@# byte-compile the package as a non-editable install would: 40 ms less CPU per run where
	@# PYTHONDONTWRITEBYTECODE keeps Python from caching it (Python still reads .pyc files)
	$(PY) -m compileall -q imu_emulator analysis
	touch $(STAMP)

# the flight's stepping loop in C++ (imu_emulator/flight/native_steps.py), linked against the
# installed jsbsim's extension module; the Python loop runs where it is absent
$(NATIVE): imu_emulator/flight/native_steps.cpp $(STAMP)
	@command -v g++ >/dev/null || { apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq g++ >/dev/null; }
	$(eval JSBSIM_DIR := $(shell $(PY) -c "import jsbsim, os; print(os.path.dirname(jsbsim.__file__))"))
	g++ -O2 -shared -fPIC -o $@ $< -L$(JSBSIM_DIR) -l:_jsbsim.so -Wl,-rpath,$(JSBSIM_DIR)

run: install
	$(VENV)/bin/imu-emulator run $(SCENARIO) --out $(OUT)

test: install
	$(VENV)/bin/pytest -q -n auto -m "not slow and not browser"

test-slow: install
	$(VENV)/bin/pytest -q -m "slow"

test-browser: install
	$(VENV)/bin/pytest -q -m "browser"

bench: install
	@# two benchmarks write the tests' synthetic log (tests/support, not shipped)
	for b in bench/bench_*.py; do PYTHONPATH=tests $(PY) $$b || exit 1; done

# the README's figures from the default scenario (needs chromium: apt-get install -y chromium)
figures: install
	$(PY) scenarios/readme_figures.py --quiet

lint: $(STAMP)
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) runs .pytest_cache $(NATIVE) imu_emulator/__pycache__/numba
