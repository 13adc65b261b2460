# Two entry points for a fresh machine (see README): `make demo` and `make test`.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
RUNTIME := $(VENV)/.runtime
STAMP := $(VENV)/.installed
# pip without .pyc compilation of every installed file (Python writes them as modules are
# imported: a third of the size) and without setuptools' editable-install warning box.
PIP := PYTHONWARNINGS=ignore $(BIN)/pip install --quiet --no-compile --disable-pip-version-check
FW := build/firmware
FUZZ_SECONDS ?= 20
# Debian packages of the firmware builds (docs/firmware.md); cmake and ninja come with the machine.
FIRMWARE_DEBS := gcc-avr avr-libc binutils-avr arduino-core-avr simavr libsimavr-dev \
	libgtest-dev clang libclang-rt-14-dev cmake ninja-build
TEST_DEBS := can-utils chromium chromium-driver gpsd-clients
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: setup demo test lint bench thesis clean firmware firmware-deps firmware-test fuzz \
	sketches docs signalk test-deps nets

# What running needs (make demo: about 930 MB, libsumo a third of it), then the test extras on
# top (MAVProxy and MAVSDK, the real GCS clients of the MAVLink tests, bring most of the rest).
$(RUNTIME): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PIP) -e .
	touch $(RUNTIME)

$(STAMP): $(RUNTIME)
	$(PIP) -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

demo: $(RUNTIME)
	$(BIN)/fleet run scenarios/convoy.yaml

# $(call quietly,WHAT,LOG,COMMANDS): one line on the console, the commands' output in LOG;
# their warnings are shown, and the log's end if they fail.
quietly = @echo "$(1) (log: $(2))"; mkdir -p $(dir $(2)); { $(3); } >$(2) 2>&1 \
	|| { tail -40 $(2); exit 1; }; grep -h 'warning:' $(2) || true

lint: $(STAMP)
	$(BIN)/ruff check .
	$(call quietly,lint-imports: the layers' contract,build/lint-imports.log,$(BIN)/lint-imports)

# $(call apt_install,WHAT,PACKAGES): those of the Debian packages that are missing, and
# nothing else (no upgrade of what is installed: --no-upgrade); apt's words in build/apt.log.
apt_install = @missing=$$(for p in $(2); do \
	  dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' \
	    || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  mkdir -p build; echo "$(1): apt-get install" $$missing "(log: build/apt.log)"; \
	  { $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install \
	    -y -qq --no-install-recommends --no-upgrade $$missing; } >build/apt.log 2>&1 \
	  || { tail -20 build/apt.log; exit 1; }; fi

firmware-deps:
	$(call apt_install,firmware-deps,$(FIRMWARE_DEBS))

# can-utils: log2asc reads the runs' can.log in tests/test_marine.py; chromium and its
# driver: the station's page in a real browser (tests/test_station.py).
test-deps:
	$(call apt_install,test-deps,$(TEST_DEBS))

# Host (GoogleTest, SITL, simavr bridge), AVR (rescuerunner.elf, egoboat.elf) and fuzzers.
firmware: firmware-deps
	$(call quietly,firmware: host build,$(FW)/host.log,cmake -S firmware -B $(FW)/host \
	  -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo && cmake --build $(FW)/host)
	$(call quietly,firmware: AVR build,$(FW)/avr.log,cmake -S firmware -B $(FW)/avr -G Ninja \
	  -DCMAKE_TOOLCHAIN_FILE=cmake/avr-gcc.cmake -DCMAKE_BUILD_TYPE=MinSizeRel \
	  && cmake --build $(FW)/avr)
	$(call quietly,firmware: fuzzers,$(FW)/fuzz.log,CC=clang CXX=clang++ cmake -S firmware \
	  -B $(FW)/fuzz -G Ninja -DFLEET_FUZZ=ON && cmake --build $(FW)/fuzz)
	@for b in rescuerunner egoboat; do echo "firmware: $$b.elf" $$(avr-size -C \
	  --mcu=atmega2560 $(FW)/avr/$$b.elf | grep -E '^(Program|Data):' | tr -s ' '); done

# Arduino IDE sketch folders (build/firmware/sketches/NAME/NAME.ino + src/), for building the
# WiFiUDP / EthernetUDP variants where the IDE has those libraries (docs/firmware.md).
sketches:
	for b in rescuerunner egoboat; do \
	  d=$(FW)/sketches/$$b; rm -rf $$d; mkdir -p $$d/src; \
	  cp firmware/core/*.h firmware/core/*.cpp firmware/avr/arduino_hardware.* \
	    firmware/avr/transport.* $$d/src/; \
	  sed 's|#include "\(.*\.h\)"|#include "src/\1"|' firmware/$$b/$$b.cpp > $$d/$$b.ino; \
	done
	@echo "Arduino IDE sketches in $(FW)/sketches/"

# The fuzzers for a bounded time each, from the vectors' seed corpus.
fuzz: firmware $(STAMP)
	rm -rf $(FW)/fuzz/corpus && $(BIN)/python firmware/fuzz/seed_corpus.py $(FW)/fuzz/corpus
	cd $(FW)/fuzz && for f in protocol nmea compass; do \
	  ./fuzz_$$f -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 corpus/$$f 2>&1 \
	    | grep -E 'Done|ERROR|SUMMARY|stat::number_of_executed_units' ; \
	  test $${PIPESTATUS[0]} -eq 0 || exit 1; done

firmware-test: firmware
	ctest --test-dir $(FW)/host --output-on-failure

# The Signal K server the marine tests read the vessels back from (tests/test_signalk.py),
# from npm at a version that runs on Debian's Node.js 20 (2.24 on need Node.js 22).
SIGNALK := build/signalk/node_modules/signalk-server/bin/signalk-server
$(SIGNALK):
	@mkdir -p build; command -v npm >/dev/null || { echo "signalk: apt-get install nodejs npm"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install \
	    -y -qq --no-install-recommends nodejs npm >build/apt-node.log 2>&1; }
	$(call quietly,signalk: npm install signalk-server@2.23.0,build/signalk.log,\
	  mkdir -p build/signalk && npm install --prefix build/signalk --no-audit --no-fund \
	  --loglevel=error signalk-server@2.23.0)

signalk: $(SIGNALK)

# Three tiers: the whole suite compiled; a subset with numba's bounds checks on (a slip in a
# kernel raises instead of corrupting memory); the reference tier, plain Python against the
# compiled code (tests/test_reference_tier.py).
test: lint firmware-test fuzz test-deps $(SIGNALK)
	$(BIN)/python -m pytest
	NUMBA_BOUNDSCHECK=1 $(BIN)/python -m pytest -m boundscheck
	NUMBA_DISABLE_JIT=1 $(BIN)/python -m pytest -m reference

thesis: $(RUNTIME)
	$(BIN)/fleet thesis

# The generated docs: docs/tables.md from the tables' declarations, the step in
# docs/architecture.md from the pipeline, docs/scenarios.md's reference from the schema, the
# manoeuvre and COLREGs tables (tests check them).
docs: $(STAMP)
	$(BIN)/python -m fleet.outputs.tables_doc > docs/tables.md
	$(BIN)/python -m fleet.outputs.pipeline_doc docs/architecture.md
	$(BIN)/python -m fleet.outputs.schema_doc docs/scenarios.md
	$(BIN)/python -m fleet.apps.manoeuvre docs/vessels.md
	$(BIN)/python -m fleet.apps.imazu docs/traffic.md

# The traffic's nets from their committed node, edge and type files (lon/lat; UTM metres in the
# net). netconvert comes with eclipse-sumo, needed only here: runs read the committed .net.xml.
NETS := scenarios/nets
NET_NAMES := gothenburg
nets: $(RUNTIME)
	$(PIP) eclipse-sumo==1.28.0
	for n in $(NET_NAMES); do $(BIN)/netconvert --node-files $(NETS)/$$n.nod.xml \
		--edge-files $(NETS)/$$n.edg.xml --type-files $(NETS)/$$n.typ.xml --proj.utm \
		--no-turnarounds --output.street-names false -o $(NETS)/$$n.net.xml; done

bench: $(RUNTIME)
	$(BIN)/python bench/world_scaling.py

clean:
	rm -rf $(VENV) build runs
