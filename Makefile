# composite_nav: the two commands of README.md, plus helpers.
#   make demo   set up, build, run the main job
#   make test   set up, build, run every test tier; prints "N passed, N failed"
SHELL := /bin/bash
ROOT  := $(abspath .)
BUILD ?= $(ROOT)/build
VENV  := $(ROOT)/.venv
# Debian's interpreter first: pyenv's python3 has no rospy/catkin_pkg (BUILD_NOTES.md).
export PATH := /usr/bin:$(PATH)
export ROS_HOME := $(BUILD)/ros_home
JOBS ?= 2

.PHONY: setup build demo test sanitize bench clean

setup:
	@bash scripts/setup.sh

# The ROS navigation stack + TEB (not in Debian), if built there (README, "Inside move_base"):
# an underlay for the nav_core plugin and the navigation-stack test tier.
NAVSTACK ?= /opt/navstack

$(BUILD)/Makefile: CMakeLists.txt package.xml
	@mkdir -p $(BUILD)
	@if [ -f $(NAVSTACK)/setup.bash ]; then echo "[build] navigation stack underlay: $(NAVSTACK)"; set +u; . $(NAVSTACK)/setup.bash; fi; \
	cd $(BUILD) && cmake $(ROOT) -DCMAKE_BUILD_TYPE=Release -DCATKIN_DEVEL_PREFIX=$(BUILD)/devel \
	  -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 \
	  -DCATKIN_ENABLE_TESTING=ON >$(BUILD)/cmake.log 2>&1 || (cat $(BUILD)/cmake.log; exit 1)

build: setup $(BUILD)/Makefile
	@$(MAKE) --no-print-directory -C $(BUILD) -j$(JOBS) all tests >$(BUILD)/build.log 2>&1 || \
	  (grep -E -A6 "error|Error" $(BUILD)/build.log | head -100; echo "build failed: see $(BUILD)/build.log"; exit 1)

demo: build
	@bash scripts/run_demo.sh "$(BUILD)"

test: build
	@bash scripts/run_tests.sh "$(BUILD)"

# The gtests under AddressSanitizer + UBSan, in their own build tree (.ci/run runs it too).
sanitize: setup
	@bash scripts/run_sanitize.sh "$(ROOT)/build_sanitize"

bench: build
	@bash scripts/run_bench.sh "$(BUILD)"

clean:
	rm -rf $(BUILD)
