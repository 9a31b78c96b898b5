# mk/book.mk -- the book: chapter notebooks executed by papermill, built by Jupyter Book 1.x.
#
# Included by the main Makefile (at its end, after STAMP and deps are defined); also usable on
# its own with an existing .venv:  make -f mk/book.mk book QUICK=1
#
#   make book                 every chapter with full parameters -> results/{tables,figures,executed}
#                             and the HTML in book/_build/html; reruns only what changed
#   make book QUICK=1         small parameters (CI, make test) -> results/quick/, book/_build/quick/html
#   make ch3                  one chapter with its defaults (what make book would run for it)
#                             (ch7: the traffic chapter; it reads make traffic's cache when complete)
#   make ch3 PARAMS="-p speed_mph 45"
#                             one chapter with other parameters (papermill -p/-y syntax) into
#                             results/runs/ch3-<hash of the parameters>/, defaults untouched
#   make book-browser         installs Debian's chromium and playwright when missing (tests/test_book.py)
#   make book-quick           the quick book (for make test)
#   make book-clean           removes the book's build and executed notebooks (not results/tables)
#
# Make dependencies: each executed notebook on its notebooks/*.py source, the library
# (grillage_lib/**/*.py and its tables), and the data the chapter reads; chapter 6 on the
# digests of the other chapters' tables (rewritten only when a table's content changes, so
# a chapter whose numbers did not change does not rerun chapter 6); the HTML on all of them
# and on book/**.

BOOK_PY    ?= $(if $(PY),$(PY),.venv/bin/python)
QUICK      ?= 0
PARAMS     ?=
ifeq ($(QUICK),1)
BOOK_RES   := results/quick
BOOK_HTML  := book/_build/quick/html
BOOK_FLAGS := --quick
else
BOOK_RES   := results
BOOK_HTML  := book/_build/html
BOOK_FLAGS :=
endif
BOOK_EXEC  := $(BOOK_RES)/executed
# in the order Make starts them (two at a time): the longest first, chapter 4 (the diagnoses) and
# chapter 5 (the sweep), so that the short ones fill the other core; chapter 6 waits for all
BOOK_NBS   := ch4_calibration ch5_sweeps ch3_model ch7_traffic ch2_criteria ch6_conclusions
BOOK_LIB   := $(shell find grillage_lib thesis -type f \( -name '*.py' -o -name '*.csv' \) -not -path '*/__pycache__/*' 2>/dev/null)
BOOK_DATA  := $(shell find data -type f 2>/dev/null)
BOOK_PAGES := $(shell find book -path book/_build -prune -o -type f -not -path '*/__pycache__/*' -print 2>/dev/null)
MATHJAX_VERSION := 3.2.2
MATHJAX_DIR := .venv/mathjax-$(MATHJAX_VERSION)
MATHJAX    := $(MATHJAX_DIR)/node_modules/mathjax/es5/tex-mml-chtml.js
# the main Makefile's bootstrap (venv from pyproject.toml, Debian libraries), when included
BOOK_BOOT  := $(if $(STAMP),deps,)

.PHONY: book book-env book-quick book-browser book-clean ch2 ch3 ch4 ch5 ch6 ch7

# the chapters run two at a time (they share no file they write; chapter 6 waits for the
# others' digests): on two cores the long chapters 4 and 5 overlap. BOOK_JOBS=1: one at a time
BOOK_JOBS  ?= 2
book:
	@$(MAKE) --no-print-directory -j$(BOOK_JOBS) $(BOOK_HTML)/.stamp
	@echo "book: $(BOOK_HTML)/index.html"

book-quick:
	@$(MAKE) --no-print-directory book QUICK=1

# environment: the project's venv (main Makefile) and MathJax 3 from npm, served by the book itself
book-env: $(BOOK_BOOT) $(MATHJAX)

$(MATHJAX):
	@command -v npm >/dev/null || { echo "npm is needed to install MathJax (Debian: apt-get install npm)"; exit 1; }
	npm install --prefix $(MATHJAX_DIR) --no-audit --no-fund --no-save --loglevel=error mathjax@$(MATHJAX_VERSION)
	@test -f $@ && touch $@

# ---- chapters --------------------------------------------------------------------------
$(BOOK_EXEC)/%.ipynb: notebooks/%.py book/_tools/run_notebook.py $(BOOK_LIB) | book-env
	$(BOOK_PY) book/_tools/run_notebook.py $< --executed $@ --results-dir $(BOOK_RES) $(BOOK_FLAGS)

$(BOOK_EXEC)/ch2_criteria.ipynb: $(wildcard data/criteria/* data/bridges/* data/vehicles/*)
$(BOOK_EXEC)/ch3_model.ipynb: $(wildcard data/bridges/* data/vehicles/*)
$(BOOK_EXEC)/ch4_calibration.ipynb: $(filter data/field_i287/% data/bridges/% data/vehicles/% data/benchmarks/% data/benchmark_cases/% data/independent_truth/%,$(BOOK_DATA)) $(wildcard thesis/tables/* results/benchmark_cases/*/truth.json)
$(BOOK_EXEC)/ch5_sweeps.ipynb: $(BOOK_DATA) $(wildcard thesis/tables/*)
# chapter 7 reads the traffic study's cache (results/cache/traffic, filled by make traffic):
# it reruns when the record, the spec, a bridge or a vehicle changes, not when the cache grows
$(BOOK_EXEC)/ch7_traffic.ipynb: $(wildcard data/traffic/* data/sweeps/traffic*.toml data/bridges/* data/vehicles/*)

# a digest of each chapter's tables, rewritten by run_notebook.py only when they change
BOOK_DIGESTS := $(patsubst %,$(BOOK_EXEC)/%.digest,ch2_criteria ch3_model ch4_calibration ch5_sweeps ch7_traffic)
$(foreach n,ch2_criteria ch3_model ch4_calibration ch5_sweeps ch7_traffic,$(eval $(BOOK_EXEC)/$(n).digest: $(BOOK_EXEC)/$(n).ipynb ;))
$(BOOK_EXEC)/ch6_conclusions.ipynb: $(BOOK_DIGESTS)

# make chN [PARAMS="-p name value ..."]
define BOOK_CHAPTER
ifeq ($(strip $(PARAMS)),)
$(1): $(BOOK_EXEC)/$(2).ipynb
else
$(1): | book-env
	$(BOOK_PY) book/_tools/run_notebook.py notebooks/$(2).py --runs-dir results/runs $(BOOK_FLAGS) $(PARAMS)
endif
endef
$(eval $(call BOOK_CHAPTER,ch2,ch2_criteria))
$(eval $(call BOOK_CHAPTER,ch3,ch3_model))
$(eval $(call BOOK_CHAPTER,ch4,ch4_calibration))
$(eval $(call BOOK_CHAPTER,ch5,ch5_sweeps))
$(eval $(call BOOK_CHAPTER,ch6,ch6_conclusions))
$(eval $(call BOOK_CHAPTER,ch7,ch7_traffic))

# ---- the HTML ----------------------------------------------------------------------------
$(BOOK_HTML)/.stamp: $(BOOK_NBS:%=$(BOOK_EXEC)/%.ipynb) $(BOOK_PAGES) $(BOOK_LIB) $(BOOK_DATA) results/manifest.csv $(MATHJAX) | book-env
	$(BOOK_PY) book/_tools/build_book.py --results-dir $(BOOK_RES) --html $(BOOK_HTML) \
	  --mathjax $(dir $(MATHJAX)) $(BOOK_FLAGS)

# ---- the browser test's needs (tests/test_book.py) ----------------------------------------
book-browser: $(BOOK_BOOT)
	@command -v chromium >/dev/null || command -v chromium-browser >/dev/null || { \
	  echo "installing Debian's chromium (headless browser test)"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }
	@$(BOOK_PY) -c "import playwright" 2>/dev/null || $(BOOK_PY) -m pip install -q playwright==1.65.2

book-clean:
	rm -rf book/_build results/executed results/quick/executed
