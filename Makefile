# katana_sm: every target builds or refreshes its own virtual environment in .venv,
# so a fresh machine with only Python needs nothing else.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= results
SEED ?= 0
# make test's pytest-xdist workers for the tests without processes or DDS: one per core
# (TEST_WORKERS=0: one process). docs/testing.md.
TEST_WORKERS ?= $(shell nproc 2>/dev/null || echo 2)
# What make venv installs, and with what: uv (default) or pip.
EXTRAS := -e '.[test,sim,sweep,ros]'
INSTALLER ?= uv

.PHONY: demo test bench lint clean venv

venv: $(STAMP)

$(STAMP): setup.py setup.cfg package.xml
	$(PYTHON) -m venv $(VENV)
	@# uv installs the releases pip would pick, in parallel and with the bytecode compiled
	@# (25 s here against pip's 70 s, docs/testing.md); pip where uv cannot be had or
	@# cannot reach the index (uv reads no pip.conf), or with INSTALLER=pip.
	@if [ '$(INSTALLER)' = uv ] && $(PY) -m pip install --quiet uv && \
	    $(VENV)/bin/uv pip install --python $(PY) --quiet --compile-bytecode $(EXTRAS); \
	then :; else \
	    [ '$(INSTALLER)' = pip ] || echo 'make: uv failed (above); installing with pip'; \
	    $(PY) -m pip install --quiet --upgrade pip && $(PY) -m pip install --quiet $(EXTRAS); \
	fi
	@$(PY) -c 'import rclpy' 2>/dev/null || echo 'make: the ROS 2 Jazzy wheels (rclpy, \
	common_interfaces, rmw_fastrtps_cpp) exist only for CPython 3.10-3.13 on Linux x86_64: \
	left out here. The node graph (make demo, katana-sm launch and record, the tests marked \
	rclpy) needs ROS 2 Jazzy here: a ROS install (source /opt/ros/jazzy/setup.bash) or \
	RoboStack. reproduce, sweep, ablate and analyze run without it. See docs/middleware.md.'
	touch $(STAMP)

demo: $(STAMP)
	$(PY) -m katana_sm.cli demo --out $(OUT) --seed $(SEED)

# Two runs at once: the tests of processes and DDS (marked realtime: their bounds are timed)
# on the workers at the normal priority, every whole graph on one of them (test/conftest.py),
# then those marked alone in one process; and beside them all, on the workers at the lowest
# priority (nice 19: they take what CPU the first leave), the rest, whose report follows.
# make fails if any fails. docs/testing.md.
test: $(STAMP)
	@# Byte-compiled once for the few hundred node processes the tests start (where
	@# PYTHONDONTWRITEBYTECODE is set, each would compile what it imports again).
	$(PY) -m compileall -q katana_sm test > /dev/null
	@log=$$(mktemp); \
	echo "make test: the tests without processes or DDS run beside these, niced; their report follows"; \
	OPENBLAS_NUM_THREADS=1 nice -n 19 $(PY) -m pytest -q -p no:cacheprovider \
	    -n $(TEST_WORKERS) --dist loadfile -m 'not realtime' test > $$log 2>&1 & rest=$$!; \
	trap 'kill $$rest 2>/dev/null; rm -f $$log; exit 130' INT TERM; \
	OPENBLAS_NUM_THREADS=1 $(PY) -m pytest -q -p no:cacheprovider \
	    -n $(TEST_WORKERS) --dist loadgroup -m 'realtime and not alone' test; timed=$$?; \
	OPENBLAS_NUM_THREADS=1 $(PY) -m pytest -q -p no:cacheprovider -m alone test; alone=$$?; \
	wait $$rest; code=$$?; cat $$log; rm -f $$log; \
	[ $$timed -eq 0 ] || exit $$timed; [ $$alone -eq 0 ] || exit $$alone; exit $$code

bench: $(STAMP)
	$(PY) -m benchmarks.run

lint: $(STAMP)
	$(PY) -m pytest -q test/test_flake8.py test/test_pep257.py test/test_copyright.py

clean:
	rm -rf $(VENV) build install log *.egg-info $(OUT)
