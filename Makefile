# sea-codegen developer entry points.  `make demo` and `make test` each create .venv first.
#
#   make venv       create .venv and install the package with its dev extras at the exact
#                   versions of constraints.txt (re-run when it or pyproject.toml changes)
#   make test       toolchain + lint + typecheck + pytest (on every core; JOBS=1: serial)
#   make toolchain  check the embedded toolchain (arm-none-eabi-gcc, newlib, qemu-system-arm,
#                   objdump); as root with apt-get install what is missing, otherwise stop
#                   with the command that installs it (firmware/install-toolchain.sh)
#   make lint       ruff check sea_codegen tests
#   make typecheck  mypy (strict, files from pyproject.toml)
#   make derive     write derivations/ and the generated formula modules of sea_codegen/gen/
#                   (model_formulas.py, seff_formulas.py, law_formulas.py: what the
#                   numeric code evaluates, without SymPy), and print the wall time
#   make generate   write generated/ (C of the KF + SEFF step, double and float32)
#   make firmware   cross-compile the float32 steps + example firmware (Cortex-M4F) into
#                   build/firmware (as root with apt-get, installs the cross compiler and
#                   newlib where missing; not QEMU, see `make toolchain`);
#                   GENERATED=DIR builds the C of another design (default generated/)
#   make demo       derive, then print SEFF gains as a table and as JSON
#   make reproduce  Table 2 + Fig. 4 + rendered-impedance Bode into results/
#   make clean      remove .venv, caches and build artefacts (not derivations/, generated/)

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.stamp

# Demo tuning: pure spring k_des = 2k on the simulation preset (Table 1).
DEMO_GAINS := gains --params simulation --k-des 2k --P 4000 --D 60

.DEFAULT_GOAL := test
.PHONY: venv toolchain test lint typecheck derive generate firmware demo reproduce clean

venv: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || { \
	  echo "error: $(PYTHON) is $$($(PYTHON) --version 2>&1); sea-codegen needs Python >= 3.11" \
	       "(set PYTHON=python3.11)" >&2; exit 1; }
	$(PYTHON) -m venv $(VENV) || { rm -rf $(VENV); \
	  echo "error: '$(PYTHON) -m venv' failed; on Debian/Ubuntu install python3-venv" \
	       "(sudo apt-get install python3-venv)" >&2; exit 1; }
	@echo "venv: pip and sea-codegen[dev] at the versions of constraints.txt (pip -q)"
	$(BIN)/python -m pip install -q -c constraints.txt pip setuptools
	@# built with the venv's pinned setuptools (build isolation would fetch the newest one
	@# [build-system] allows); setuptools' one notice on editable installs is not printed
	PYTHONWARNINGS=ignore::UserWarning:setuptools.command.editable_wheel \
	  $(BIN)/python -m pip install -q -c constraints.txt --no-build-isolation -e '.[dev]'
	@echo "venv: $$($(BIN)/python -m pip freeze --exclude-editable | wc -l) distributions," \
	      "$$($(BIN)/mypy --version | cut -d' ' -f1-2), $$($(BIN)/ruff --version)," \
	      "pytest $$($(BIN)/python -c 'import pytest; print(pytest.__version__)')"
	touch $@

lint: $(STAMP)
	$(BIN)/ruff check sea_codegen tests benchmarks

typecheck: $(STAMP)
	$(BIN)/mypy

toolchain:
	@bash firmware/install-toolchain.sh

# toolchain first: without it make stops there (with -j: at the latest before pytest)
# pytest on every core (pytest-xdist; JOBS=1 runs it in this process). The slow tests come
# first (tests/conftest.py) and go out one at a time: xdist's default hands each worker a
# first chunk of an eighth of the suite, which put every slow test on one worker (343 s busy
# against the other's 261 s). --dist loadgroup keeps the modules whose module fixture serves
# many tests on one worker (conftest's SHARED_FIXTURES), --no-loadscope-reorder the order
# (benchmarks/bench_suite.py: wall 0.97, CPU 0.99 of one test at a time, measured)
JOBS ?= auto
test: toolchain $(STAMP) lint typecheck
	$(BIN)/python -m pytest -q -n $(JOBS) --dist loadgroup --no-loadscope-reorder

derive: $(STAMP)
	@start=$$(date +%s.%N); \
	$(BIN)/sea-codegen derive --out derivations --formulas sea_codegen; \
	rc=$$?; \
	end=$$(date +%s.%N); \
	awk -v s="$$start" -v e="$$end" 'BEGIN { printf "make derive: wall time %.1f s\n", e - s }'; \
	exit $$rc

generate: $(STAMP)
	$(BIN)/sea-codegen generate --out generated

GENERATED ?= generated
firmware:
	bash firmware/build.sh build/firmware $(GENERATED)

demo: derive generate
	@echo "== verify: generated C (double, float32) against the NumPy reference"
	$(BIN)/python -m pytest -q -p no:cacheprovider tests/test_cbuild.py \
	    -k "one_step_equivalence or float32_one_step_bound or closed_loop_trajectory"
	@echo "== simulate: Table 2 with the generated C in the loop, figures into results/"
	$(BIN)/sea-codegen reproduce --out results
	@cat results/table2.md
	@echo "== SEFF gains for k_des = 2k"
	$(BIN)/sea-codegen $(DEMO_GAINS)
	$(BIN)/sea-codegen $(DEMO_GAINS) --json
	@echo
	@echo "make demo: done."
	@echo "  derivations/derivations.md   every derived equation (LaTeX)"
	@echo "  derivations/errata.md        the paper's printed equations checked against them"
	@echo "  derivations/expressions.json the expressions, machine-readable (SymPy srepr)"
	@echo "  generated/                   C of the 1 kHz steps (SEFF, BIC), double and float32"
	@echo "  results/                     Table 2 (table2.md/.json), fig4_ellipsoids.png,"
	@echo "                               bode_impedance.png (simulation preset)"

reproduce: $(STAMP)
	$(BIN)/sea-codegen reproduce --out results

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache .mypy_cache .ruff_cache .hypothesis
	find sea_codegen tests benchmarks -name __pycache__ -type d -prune -exec rm -rf {} + 2>/dev/null || true
