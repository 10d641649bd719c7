# The README's two commands: `make demo` and `make test`.  On first use either one builds
# everything it needs: .venv/ with the pinned dependencies (requirements.lock), the six
# packages installed into it (editable), and the colcon workspace (install/) for `ros2 run`.

PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
PACKAGES := ptc_msgs_util ptc_controller ptc_baxter_sim ptc_trajectory ptc_bringup ptc_tools
READY := $(VENV)/.ptc-ready
PACKAGE_FILES := $(foreach p,$(PACKAGES),src/$(p)/setup.py src/$(p)/setup.cfg src/$(p)/package.xml)
PYTEST_ARGS ?=

.PHONY: demo test bench build setup clean

demo: $(READY)
	$(BIN)/ptc demo

test: $(READY)
	$(BIN)/python -m pytest $(PYTEST_ARGS)

bench: $(READY)
	$(BIN)/ptc bench offline
	$(BIN)/ptc bench loop
	$(BIN)/ptc bench sweep

setup: $(READY)

# The colcon workspace (symlink install: sources edits are live).  `ros2 run` layout:
# install/<pkg>/lib/<pkg>/<executable>.
build: $(READY)
	. $(BIN)/activate && colcon build --symlink-install --base-paths src

$(READY): requirements.lock $(PACKAGE_FILES)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check \
		"$$(grep '^pip==' requirements.lock)"
	$(BIN)/python -m pip install --quiet -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation \
		$(foreach p,$(PACKAGES),-e src/$(p))
	. $(BIN)/activate && colcon build --symlink-install --base-paths src > /dev/null
	touch $@

clean:
	rm -rf build install log
