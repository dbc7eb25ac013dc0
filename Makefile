# Two entry points for a fresh Debian machine, run as root: `make demo` and `make test`.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
APT_PACKAGES := ffmpeg espeak-ng gettext sox libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1 chromium chromium-driver fonts-dejavu-core poppler-utils postgresql nodejs
export PYOPENGL_PLATFORM := egl
export PYTHONHASHSEED := 0

.PHONY: setup demo test test-sqlite test-postgres

$(VENV)/.installed: requirements.txt
	@missing=$$(for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages: $$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	fi
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r requirements.txt
	touch $@

# three.js (served to the live head's pages) and the Khronos glTF validator (tests), from the npm registry.
LIVE_JS := evalsite/live
$(LIVE_JS)/node_modules/.installed: $(LIVE_JS)/package-lock.json
	@command -v npm >/dev/null || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq npm >/dev/null; }
	npm ci --prefix $(LIVE_JS) --no-audit --no-fund --loglevel=error
	touch $@

setup: $(VENV)/.installed $(LIVE_JS)/node_modules/.installed

# `make demo DEMO_ARGS=--full` builds the paper's 220 videos.
demo: setup
	bash scripts/demo $(DEMO_ARGS)

test: setup test-sqlite test-postgres

test-sqlite:
	$(PY) -m pytest -n 2 --dist loadfile --timeout 900

# The database-backed part of the suite again, against a real PostgreSQL server.
test-postgres:
	bash scripts/ensure-postgres
	DATABASE_URL=$${DATABASE_URL:-postgres://postgres@127.0.0.1:5432/vpl} \
	  $(PY) -m pytest -n 2 --dist loadfile --timeout 900 -m "not e2e" tests/stimuli tests/studies tests/analysis tests/evalsite tests/live tests/vpl \
	  || [ $$? -eq 5 ]  # 5: no test collected, while an app has none yet
