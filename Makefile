# The two commands of the quick start: `make run` and `make test`. Both create .venv on first use.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: run test lint bench screenshot bundle bundle-smoke clean

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[test]'
	@touch $(STAMP)

run: $(STAMP)
	$(BIN)/telesim-gui

test: $(STAMP)
	QT_QPA_PLATFORM=offscreen $(BIN)/python -m pytest -q
	$(BIN)/lint-imports --no-cache
	$(BIN)/ruff check .

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/lint-imports --no-cache

# Regenerates the README's screenshots under a real X server (needs Debian's xvfb): the window on
# a laptop's screen and a desktop's, Baxter and the limits dialog on the laptop's, study mode and
# replay on the desktop's (`telesim-gui screenshots --help`; each scene in folders of its own).
SHOTS := resources/screenshots
screenshot: $(STAMP)
	xvfb-run -a -s "-screen 0 1366x768x24" $(BIN)/telesim-gui screenshots $(SHOTS) --size 1366x768 \
		--scene main --scene baxter --scene limits
	xvfb-run -a -s "-screen 0 1920x1080x24" $(BIN)/telesim-gui screenshots $(SHOTS) --size 1920x1080 \
		--scene main --scene study --scene replay

# The desktop bundle (installer/README.md): dist/telesim-gui/, one folder, run without Python.
BUNDLE_STAMP := $(VENV)/.bundle-stamp

$(BUNDLE_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[bundle]'
	@touch $(BUNDLE_STAMP)

bundle: $(BUNDLE_STAMP)
	$(BIN)/pyinstaller --noconfirm --log-level WARN --distpath dist --workpath build/pyinstaller installer/telesim-gui.spec
	@du -sh dist/telesim-gui

bundle-smoke:
	installer/smoke.sh dist/telesim-gui

clean:
	rm -rf $(VENV) .pytest_cache build dist *.egg-info
