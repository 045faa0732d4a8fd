# The two commands a newcomer needs: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
PACKAGES := protocol skeleton comau_description run_files stream_feed media lpc teleop_server c5g_client nao_client measurement teleop_faults teleop_cli collision visual ros2_wire robot_body ros2_bridge kits
FUZZ_SECONDS ?= 60
SOAK_SECONDS ?= 600

.PHONY: test lint typecheck pytest demo bench fuzz soak clean lock lock-check

UV_VERSION := 0.13.15
UV := .uv/bin/uv
# uv installs exactly what uv.lock says (`--frozen`: never re-resolved on the way), with the
# interpreter $(PYTHON) names, never one it downloads. `--inexact`: the ROS 2 wheels (the ros2
# extra) each carry a second, egg-info distribution of their own name (`ros-rclpy` holds `rclpy`),
# which the lock does not list: an exact sync of an existing venv uninstalls those, and with them
# the wheels' files (rclpy no longer imports). A package dropped from the lock then stays in the
# venv until `make clean`.
UV_SYNC := UV_PYTHON_DOWNLOADS=never UV_PROJECT_ENVIRONMENT=$(VENV) $(UV) sync --frozen --inexact --python $(PYTHON)
# The full install (tests, camera, ROS 2 wheels); the demo's is the product alone.
FULL_EXTRAS := --extra dev --extra camera --extra ros2

$(UV):
	$(PYTHON) -m venv .uv
	.uv/bin/pip install --quiet uv==$(UV_VERSION)

# Rebuilt only when the project's dependencies or their lock change.
$(VENV)/.installed: pyproject.toml uv.lock | $(UV)
	$(UV_SYNC) $(FULL_EXTRAS)
	touch $@

.venv: $(VENV)/.installed

# The demo needs the product alone: a venv made by `make .venv` (or `make test`) already has it.
$(VENV)/.demo-installed: pyproject.toml uv.lock | $(UV)
	if [ -f $(VENV)/.installed ]; then $(UV_SYNC) $(FULL_EXTRAS); else $(UV_SYNC); fi
	touch $@

# Re-resolves every dependency (a deliberate act): commit the new uv.lock with what changed it.
lock: $(UV)
	$(UV) lock --upgrade

# Fails when uv.lock no longer matches pyproject.toml (a dependency added but not locked).
lock-check: $(UV)
	@$(UV) lock --check || { echo "make lock-check: uv.lock does not match pyproject.toml;" \
	    "run '$(UV) lock' (locks what changed, keeps the other pins) or 'make lock'" \
	    "(re-resolves everything), then commit uv.lock" >&2; exit 1; }

lint: .venv
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: .venv
	$(BIN)/mypy $(wildcard $(PACKAGES))

pytest: .venv
	$(BIN)/pytest

test: lock-check lint typecheck pytest

demo: $(VENV)/.demo-installed
	$(BIN)/teleop-demo

bench: .venv
	$(BIN)/python benchmarks/run_all.py

fuzz: .venv
	$(UV_SYNC) $(FULL_EXTRAS) --extra fuzz
	$(BIN)/python fuzz/run_all.py --seconds $(FUZZ_SECONDS)

soak: .venv
	$(BIN)/python benchmarks/soak.py --duration-s $(SOAK_SECONDS)

clean:
	rm -rf $(VENV) .uv build *.egg-info .pytest_cache .mypy_cache .ruff_cache
