# Set-up and everyday commands. Each target installs what it needs on a fresh machine.
SHELL := /bin/bash
PY ?= python3
VENV := .venv
STAMP := .stamps
PKGS := $(wildcard src/*/package.xml)
SRC := $(shell find src -type f -not -path '*/__pycache__/*')
ROS_ENV := source $(VENV)/bin/activate && source install/setup.bash

.PHONY: all setup build test test-fast lint demo example-bag bench experiments clean

all: build

$(STAMP)/venv: requirements.txt
	@mkdir -p $(STAMP)
	test -x $(VENV)/bin/python || $(PY) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade pip
	$(VENV)/bin/python -m pip install --quiet -r requirements.txt
	@touch $@

setup: $(STAMP)/venv

# The ROS wheels install their ament index and CMake configs into the venv's prefix: the
# interface package prr_msgs finds rosidl and its typesupports there.
WHEEL_PATHS := export AMENT_PREFIX_PATH="$$VIRTUAL_ENV$${AMENT_PREFIX_PATH:+:$$AMENT_PREFIX_PATH}" \
  CMAKE_PREFIX_PATH="$$VIRTUAL_ENV$${CMAKE_PREFIX_PATH:+:$$CMAKE_PREFIX_PATH}"

$(STAMP)/build: $(STAMP)/venv $(SRC)
	set -o pipefail && source $(VENV)/bin/activate && $(WHEEL_PATHS) && python -m colcon build \
	  --base-paths src --event-handlers console_cohesion- summary- 2>&1 | grep -v "doesn't contain any 'local_setup" | tail -n 3
	$(ROS_ENV) && python -m prr_experiments.loop
	@touch $@

build: $(STAMP)/build

lint: $(STAMP)/venv
	$(VENV)/bin/ruff check src test
	$(VENV)/bin/ruff format --check src test

test: build lint
	$(ROS_ENV) && python -m pytest -q

test-fast: build lint  # the unit tests: no processes, no graph, no closed loop
	$(ROS_ENV) && python -m pytest -q -m "not integration"

demo: build
	$(ROS_ENV) && export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST && python -m prr_experiments.demo

example-bag: build  # bags/example from the current code (lockstep, deterministic)
	$(ROS_ENV) && export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST && python -m prr_experiments.example_bag --out bags/example

experiments: build
	$(ROS_ENV) && export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST && python -m prr_experiments.experiments --graph-check

bench: build
	$(ROS_ENV) && export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST && python bench/cores.py && python bench/plant_lockstep.py && python bench/graph_rate.py && python bench/realtime_latency.py && python bench/bridge_realtime.py

clean:
	rm -rf build install log $(STAMP)
