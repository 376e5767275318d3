# povsky — daylight re-rendering for POV-Ray.
# Fresh machine:  make demo   (set up, bake the bundled interior, a still and a day video in out/)
#                 make test   (set up, run the test suite with real POV-Ray renders)
#                 make check  (the tests that need no POV-Ray: the fast loop)

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
POVSKY := $(BIN)/povsky
# POV-Ray's own example scenes (Debian povray-examples): the corpus (make corpus, a smoke test)
POV_EXAMPLES := /usr/share/doc/povray/examples

SCENE   ?= scenes/interior.pov
DATE    ?= 2026-06-21
LAT     ?= 39.95
LON     ?= -75.19
TZ_NAME ?= America/New_York
TIME    ?= 17:30
PLACE   ?= Philadelphia
SIZE    ?= 320x240
QUALITY ?= medium
ORDER   ?= 2
OUT     ?= out
JOBS    ?=
JOBS_OPT := $(if $(JOBS),--jobs $(JOBS),)


.PHONY: lock test-latest
.PHONY: setup povray browser test check bench-quick demo bake still animate basis plan report lint bench clean corpus

setup: povray browser $(VENV)/.installed

povray:
	@{ command -v povray >/dev/null 2>&1 && [ -d $(POV_EXAMPLES) ]; } || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "povsky: POV-Ray or its example scenes not found, installing Debian's povray, povray-includes, povray-examples (apt-get)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq povray povray-includes povray-examples >/dev/null; \
	  else \
	    echo "povsky: POV-Ray is missing. Install it with: sudo apt-get install povray povray-includes povray-examples" >&2; exit 1; \
	  fi; }
	@povray --version 2>&1 | grep -m1 'POV-Ray' || true

# Debian's chromium + chromium-driver for the browser tests of `povsky view`
# (tests/view/test_view_browser.py; they skip, saying why, when no browser can be installed)
browser:
	@{ command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; } || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "povsky: chromium not found, installing Debian's chromium, chromium-driver (apt-get) for the view tests"; \
	    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null; } \
	      || echo "povsky: could not install chromium; the browser tests of povsky view will skip" >&2; \
	  else \
	    echo "povsky: no chromium + chromedriver (sudo apt-get install chromium chromium-driver); the browser tests of povsky view will skip" >&2; \
	  fi; }

# The tested set is pinned (requirements/constraints.txt): a fresh install gets the versions the
# suite passed on, not whatever is newest that day.  `make lock` refreshes the pins on purpose;
# `make test-latest` runs the suite on the newest versions in a venv of its own.
CONSTRAINTS := requirements/constraints.txt
LATEST_VENV ?= .venv-latest

$(VENV)/.installed: pyproject.toml $(CONSTRAINTS)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -c $(CONSTRAINTS) -e '.[dev]'
	@touch $@

# the newest versions pyproject.toml allows, pinned into requirements/constraints.txt
lock:
	rm -rf $(LATEST_VENV) && $(PYTHON) -m venv $(LATEST_VENV)
	$(LATEST_VENV)/bin/pip install -q --upgrade pip
	$(LATEST_VENV)/bin/pip install -q -e '.[dev]'
	@{ sed -n '1,3p' $(CONSTRAINTS); \
	  echo "# Generated $$(date +%F) on Python $$($(PYTHON) -c 'import platform; print(platform.python_version())')."; \
	  $(LATEST_VENV)/bin/pip freeze --exclude-editable | grep -v '^povsky'; } > $(CONSTRAINTS).new
	mv $(CONSTRAINTS).new $(CONSTRAINTS)
	@echo "povsky: $(CONSTRAINTS) updated; run make test before committing it"

# the suite on the newest versions (unpinned), beside the pinned .venv
test-latest: povray browser
	rm -rf $(LATEST_VENV) && $(PYTHON) -m venv $(LATEST_VENV)
	$(LATEST_VENV)/bin/pip install -q --upgrade pip
	$(LATEST_VENV)/bin/pip install -q -e '.[dev]'
	$(LATEST_VENV)/bin/pip freeze --exclude-editable | grep -iE '^(numpy|hypothesis|scipy|pvlib|openimageio|matplotlib)=' || true
	$(LATEST_VENV)/bin/pytest -q $(PYTEST_PAR) $(PYTEST_ARGS); $(NO_TESTS)

# The suite in parallel (pytest-xdist): three workers per core, because most of a test's POV-Ray
# time is sleep, not CPU (POV-Ray 3.7's front end polls its back end: a 32x24 render takes
# 0.65 s wall and 0.02 s CPU, docs/pov-facts.md).  Measured on 2 cores: with 2 workers the
# suite's per-test profile was 576 s of CPU in 1259 s of test time and half the tests took
# 12.5 min; 4 workers ran all of it in 8:17.  With 1730 tests (clean clones, one after the
# other, 2026-12-17): 4 workers 598 s, 6 workers 551 s (load average 3-5: still idle CPU).  The tests of a module that share a module-scoped bake stay
# on one worker (tests/conftest.py).  TEST_JOBS=0 runs it serially.
TEST_JOBS ?= $(shell echo $$(( 3 * $$(nproc 2>/dev/null || echo 1) )))
PYTEST_PAR := $(if $(filter 0,$(TEST_JOBS)),,-n $(TEST_JOBS) --dist loadgroup)
# more pytest options, e.g. make test PYTEST_ARGS="--durations=25"
PYTEST_ARGS ?=
# pytest's exit status 5 means it collected no test at all: a broken suite, said so in words.
NO_TESTS = rc=$$?; [ $$rc -ne 5 ] || echo "povsky: error: pytest collected no tests (exit 5):" \
	"the test suite did not load; run $(BIN)/pytest --collect-only to see why" >&2; exit $$rc

test: setup
	$(BIN)/pytest -q $(PYTEST_PAR) $(PYTEST_ARGS); $(NO_TESTS)

# The fast loop: every test that needs no POV-Ray, with POV-Ray hidden (tests/conftest.py), so
# a test that runs it without the `povray` marker fails here.
check: $(VENV)/.installed
	POVSKY_TEST_NO_POVRAY=1 $(BIN)/pytest -q -m "not povray" $(PYTEST_PAR) $(PYTEST_ARGS); $(NO_TESTS)

lint: setup
	$(BIN)/ruff check povsky tests bench scripts

BAKE_DIR = $(basename $(SCENE)).povsky
PLACE_OPTS = --date $(DATE) --lat $(LAT) --lon $(LON) --tz $(TZ_NAME) --place "$(PLACE)"

demo: setup
	@start=$$(date +%s); \
	$(POVSKY) animate $(SCENE) $(PLACE_OPTS) --size $(SIZE) --quality $(QUALITY) \
	  --order $(ORDER) $(JOBS_OPT) -o $(OUT)/day.mp4 && \
	$(POVSKY) still $(BAKE_DIR) $(PLACE_OPTS) --time $(TIME) --label -o $(OUT)/still.png && \
	echo "demo: $(OUT)/day.mp4 and $(OUT)/still.png in $$(( $$(date +%s) - start )) s"

bake: setup
	$(POVSKY) bake $(SCENE) --size $(SIZE) --quality $(QUALITY) --order $(ORDER) $(JOBS_OPT)

still: setup
	$(POVSKY) still $(BAKE_DIR) $(PLACE_OPTS) --time $(TIME) --label -o $(OUT)/still.png

animate: setup
	$(POVSKY) animate $(SCENE) $(PLACE_OPTS) --size $(SIZE) --quality $(QUALITY) \
	  --order $(ORDER) $(JOBS_OPT) -o $(OUT)/day.mp4

basis: setup
	$(POVSKY) basis --order $(ORDER) --directions paper

# every bench in seconds at tiny sizes (tests/test_bench_quick.py runs these in make test)
bench-quick: setup
	@set -e; for b in bench/bench_*.py; do echo "== $$b --quick"; $(BIN)/python $$b --quick >/dev/null; done

bench: setup
	$(BIN)/python bench/bench_weights.py
	$(BIN)/python bench/bench_bake.py
	$(BIN)/python bench/bench_compose.py
	$(BIN)/python bench/bench_plan.py
	$(BIN)/python bench/bench_farm.py
	$(BIN)/python bench/bench_view.py
	$(BIN)/python bench/bench_day.py

clean:
	rm -rf $(OUT) scenes/*.povsky .pytest_cache .ruff_cache .hypothesis

plan: setup
	$(POVSKY) plan $(SCENE) $(PLACE_OPTS) --size $(SIZE) --quality $(QUALITY)

report: setup
	$(POVSKY) report $(SCENE) --orders 1,2,3,4 --qualities draft,medium --size $(SIZE)

corpus: setup
	$(BIN)/python scripts/corpus.py --out out/corpus
