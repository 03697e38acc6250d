# quadsim: `make report` runs the main job, `make test` runs every test. Both set up what they need.
SHELL := /bin/bash
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.stamp-install
SYSSTAMP := .venv/.stamp-sysdeps
# Debian packages: check_urdf (URDF test), cmocka (C tests), clang (fuzzing), the Cortex-M4F toolchain.
SYS_PKGS := liburdfdom-tools libcmocka-dev clang libclang-rt-14-dev gcc-arm-none-eabi libnewlib-arm-none-eabi cmake
SYS_PROBE := command -v check_urdf && command -v clang && command -v arm-none-eabi-gcc && command -v cmake \
	&& test -f /usr/include/cmocka.h && test -d /usr/lib/arm-none-eabi/newlib

.PHONY: all setup sysdeps report results test test-python firmware firmware-test firmware-arm fuzz urdf check clean

all: test

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

$(STAMP): $(BIN)/python setup.cfg pyproject.toml
	$(BIN)/pip install -q -e '.[test,cluster]'
	touch $@

$(SYSSTAMP): | $(BIN)/python
	@if ! ( $(SYS_PROBE) ) >/dev/null 2>&1; then \
	  echo "installing system packages: $(SYS_PKGS)"; \
	  if [ "$$(id -u)" != 0 ]; then SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $(SYS_PKGS) >/dev/null; \
	fi
	touch $@

setup: $(STAMP) $(SYSSTAMP)

sysdeps: $(SYSSTAMP)

urdf: setup
	$(BIN)/quadsim urdf

# The main job: the turn-gait report of the `thesis` variant (committed in results/turn-thesis/).
report: setup
	$(BIN)/quadsim report turn --variant thesis --out results/turn-thesis
	@echo "report: results/turn-thesis/report.md (plots and report.json beside it)"

# Every committed result that a command regenerates (the long studies are in benchmarks/).
results: report
	$(BIN)/quadsim report straight --variant thesis --out results/straight-thesis

# C tests first (seconds), then every pytest test.
test: setup firmware-test
	$(BIN)/python -m pytest -q

test-python: setup
	$(BIN)/python -m pytest -q

# Host firmware build (core, host HAL, cmocka tests, libquadsim_fw.so for the Python binding).
FW_BUILD := firmware/build
FUZZ_SECONDS ?= 60

firmware: sysdeps
	cmake -S firmware -B $(FW_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
	cmake --build $(FW_BUILD) -j

firmware-test: firmware
	cd $(FW_BUILD) && ctest --output-on-failure

# Cortex-M4F cross build: static library + linked STM32L476 image, sizes printed.
firmware-arm: sysdeps
	$(MAKE) -C firmware/arm

# libFuzzer run of the protocol parser (clang, ASan + UBSan); fails on any crash.
fuzz: sysdeps
	$(MAKE) -C firmware/fuzz run FUZZ_SECONDS=$(FUZZ_SECONDS)

clean:
	rm -rf firmware/build firmware/build-arm firmware/build-fuzz .pytest_cache
