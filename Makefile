# Two commands for a fresh machine: `make demo` and `make test` (README "Quick start").
VENV    ?= .venv
PY      := $(VENV)/bin/python
STAMP   := $(VENV)/.installed
OUT     ?= out/demo

.PHONY: demo test test-fast install system-deps kickcat lint bench docs clean

$(PY):
	@echo "make: creating $(VENV) (python3 -m venv)"
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# Reinstall whenever the Python package, the Rust crates or the build metadata change.
$(STAMP): $(PY) pyproject.toml Cargo.toml $(shell find crates -name '*.rs' -o -name Cargo.toml) $(shell find python -name '*.py')
	@echo "make: installing vivrig and its dependencies into $(VENV), building the Rust core in"
	@echo "      release mode (cargo, through maturin): 2-4 minutes on 2 cores the first time, quiet"
	@echo "      meanwhile; later builds take seconds"
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

demo: install
	$(VENV)/bin/vivrig demo --out $(OUT)

# What the tests need from the system: Debian's chromium for the browser tests (driven by
# Playwright from PyPI, no `playwright install`), iproute2's `ip` for the EtherCAT tests'
# network namespace and veth pair, which also need root, and a C++ toolchain with KickCAT's
# two libraries for its simulator. Each is a command or a header (a path); installed when we
# are root, as CI is; otherwise named.
system-deps:
	@for need in chromium:chromium firefox-esr:firefox-esr ip:iproute2 cmake:cmake g++:g++ \
	    /usr/include/nlohmann/json.hpp:nlohmann-json3-dev /usr/include/tinyxml2.h:libtinyxml2-dev; do \
	  cmd=$${need%%:*}; pkg=$${need##*:}; \
	  case $$cmd in /*) [ -e $$cmd ] && continue;; *) command -v $$cmd >/dev/null 2>&1 && continue;; esac; \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "make: installing Debian's $$pkg for the tests (apt-get)"; \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -q $$pkg >/dev/null || \
	      { apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q $$pkg >/dev/null; } || exit 1; \
	  else \
	    echo "make: the tests need Debian's $$pkg ($$cmd): run 'apt-get install $$pkg' as root" >&2; exit 1; \
	  fi; \
	done
	@[ "$$(id -u)" = 0 ] || { echo "make: the EtherCAT tests make a network namespace and open raw sockets: run 'make test' as root (or with CAP_NET_ADMIN and CAP_NET_RAW)" >&2; exit 1; }

# KickCAT's network simulator (third_party/kickcat, CeCILL-C): an EtherCAT SubDevice this
# project did not write, for the interop tests (tests/system/test_kickcat.py).
KICKCAT := $(VENV)/kickcat/simulation/network_simulator
$(KICKCAT): $(shell find third_party/kickcat -type f) | system-deps $(PY)
	@echo "make: building KickCAT's network simulator (third_party/kickcat) for the interop tests:"
	@echo "      about 2 minutes on 2 cores the first time, quiet meanwhile (log: $(VENV)/kickcat.log)"
	@cmake -S third_party/kickcat -B $(VENV)/kickcat -DCMAKE_BUILD_TYPE=Release > $(VENV)/kickcat.log 2>&1 && \
	  cmake --build $(VENV)/kickcat --target network_simulator -j2 >> $(VENV)/kickcat.log 2>&1 || \
	  { tail -n 30 $(VENV)/kickcat.log; echo "make: building KickCAT failed; its log: $(VENV)/kickcat.log" >&2; exit 1; }

kickcat: $(KICKCAT)

# The tiers (docs/architecture.md, "Tests"): tests/unit and tests/integration need no real
# time, no root and no browser, and run on both cores in under 90 s; tests/system holds the
# long reproductions of the paper and of published water features (both cores), then what
# runs on the wall clock (marked `realtime`: the real-time loop, the bus, the browser), one at
# a time, as those share the machine's timing.
test-fast: install
	cargo test --quiet -p vivrig-core
	$(PY) -m pytest tests/unit tests/integration -n 2

test: install system-deps kickcat
	cargo test --quiet
	@echo "make: the core again without the Linux real-time path (--no-default-features), as other platforms build it"
	cargo test --quiet -p vivrig-core --no-default-features
	$(PY) -m pytest tests/unit tests/integration -n 2
	$(PY) -m pytest tests/system -n 2 -m "not realtime"
	$(PY) -m pytest tests/system -m realtime

lint: install
	$(VENV)/bin/ruff check python tests benchmarks
	$(VENV)/bin/ruff format --check python tests benchmarks
	$(PY) -m mypy python/vivrig
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings

# The API reference from the docstrings (Sphinx, offline): out/docs/index.html
docs: install
	$(PY) -m sphinx -W -q -b html docs/api out/docs
	@echo "make: wrote out/docs/index.html"

bench: install
	$(PY) benchmarks/run.py

clean:
	rm -rf $(VENV) target out
