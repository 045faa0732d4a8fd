# The two commands a newcomer needs: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
PACKAGES := protocol lpc teleop_server c5g_client nao_client measurement teleop_faults teleop_cli collision visual ros2_wire ros2_bridge kits
FUZZ_SECONDS ?= 60
SOAK_SECONDS ?= 600

.PHONY: test lint typecheck pytest demo bench fuzz soak clean

# Rebuilt only when the project's dependencies change.
$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $@

.venv: $(VENV)/.installed

lint: .venv
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: .venv
	$(BIN)/mypy $(wildcard $(PACKAGES))

pytest: .venv
	$(BIN)/pytest

test: lint typecheck pytest

demo: .venv
	$(BIN)/teleop-demo

bench: .venv
	$(BIN)/python benchmarks/run_all.py

fuzz: .venv
	$(BIN)/pip install --quiet -e '.[fuzz]'
	$(BIN)/python fuzz/run_all.py --seconds $(FUZZ_SECONDS)

soak: .venv
	$(BIN)/python benchmarks/soak.py --duration-s $(SOAK_SECONDS)

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .mypy_cache .ruff_cache
