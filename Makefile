# The two entry points a new user needs, `make run` and `make test`. Each installs what it
# needs on first use: uv (pinned with hashes in requirements-uv.txt) into .tools/, then
# every dependency, runtime and dev, exactly as uv.lock says, into .venv/.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
TOOLS := .tools
UV := $(TOOLS)/bin/uv
STAMP := $(VENV)/.installed
OUT := out
# uv uses this machine's Python, never one it downloads, and installs only from the lock.
export UV_PYTHON_DOWNLOADS := never
export UV_PROJECT_ENVIRONMENT := $(VENV)

.PHONY: run test lint install lock clean

$(UV): requirements-uv.txt
	test -x $(TOOLS)/bin/python || $(PY) -m venv $(TOOLS)
	$(TOOLS)/bin/python -m pip install --quiet --disable-pip-version-check \
		--require-hashes --no-deps -r requirements-uv.txt
	touch $(UV)

$(STAMP): uv.lock pyproject.toml $(UV)
	$(UV) sync --locked --all-extras --python $(PY) --quiet
	touch $(STAMP)

install: $(STAMP)

# Refresh the lock on purpose: the newest releases pyproject.toml's ranges allow.
lock: $(UV)
	$(UV) lock --upgrade --python $(PY)

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

# systemd-analyze checks the generated units; Mesa's EGL renders `recording video` offscreen
# (MUJOCO_GL=egl: libEGL, its Mesa vendor library, libOpenGL, the software rasteriser).
GL_PACKAGES := libegl1 libegl-mesa0 libopengl0 libgl1-mesa-dri
SYSTEM_TOOLS := command -v systemd-analyze >/dev/null && dpkg -s $(GL_PACKAGES) >/dev/null 2>&1 || \
	{ apt-get update -qq && apt-get install -y -qq --no-install-recommends systemd $(GL_PACKAGES); }

test: lint
	@$(SYSTEM_TOOLS)
	$(BIN)/pytest

run: $(STAMP)
	mkdir -p $(OUT)
	$(BIN)/cableroute route deploy/scenarios/default.yaml --json $(OUT)/route.json \
		--plot $(OUT)/route.png

clean:
	rm -rf $(VENV) $(TOOLS) .mypy_cache .ruff_cache .pytest_cache
