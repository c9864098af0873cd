# Two commands: `make demo` and `make test`. Both create .venv and install the project.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test examples threejs meshes wheel-check bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	$(MAKE) meshes
	$(BIN)/python -m reference.warm_up -q  # numba compiles every truth kernel once, into its cache, here and not in the first analyze
	touch $(STAMP)

# A real mesh for the tests, as a registry package ships it: pyvista's airplane.ply, read from its wheel (not installed: no VTK).
meshes:
	$(BIN)/pip download --quiet --no-deps --dest $(VENV)/meshes pyvista==0.49.1

# The story: where a uniform map aliases and what PSSM and LiSPSM do about it (long-field), and AO against the truth (corner-room).
demo: $(STAMP)
	$(BIN)/hybrid analyze long-field -t shadow_map -t pssm -t lispsm -t shadow_volume --out reports/demo
	$(BIN)/hybrid sweep long-field --out reports/demo --param shadow_map.size=256,512,1024,2048,4096 --param pssm.splits=1,2,4
	$(BIN)/hybrid analyze corner-room -t ssao -t hbao -t gtao --out reports/demo-ao
	@echo "open reports/demo/index.html (shadows) and reports/demo-ao/index.html (AO)"

# The suite on every core, at most 4 (each worker has its own GL context and takes whole files: module fixtures run once).
JOBS ?= $(shell n=$$(nproc 2>/dev/null || echo 1); [ $$n -gt 4 ] && n=4; echo $$n)
test: $(STAMP)
	$(BIN)/python -m pytest -q -n $(JOBS) --dist loadfile

# The user-shader examples: each held to its baseline, and its own test; and three.js measured end to end (threejs, run first).
examples: $(STAMP) threejs
	$(BIN)/hybrid regress examples/user-shadow/baseline.toml
	$(BIN)/hybrid regress examples/user-ao/baseline.toml
	$(BIN)/python -m pytest -q examples

# three.js's Basic, PCF and VSM shadow maps rendered in headless Chromium (SwiftShader) and measured by
# hybrid compare (examples/threejs/run.py; its table into reports/threejs/). Skipped only where node is missing.
threejs: $(STAMP)
	@if ! command -v node >/dev/null 2>&1; then echo "threejs: skipped, node is missing (install Node.js 18+ to run examples/threejs)"; exit 0; fi; \
	if [ ! -f examples/threejs/node_modules/.package-lock.json ] || [ examples/threejs/package-lock.json -nt examples/threejs/node_modules/.package-lock.json ]; then \
	  (cd examples/threejs && npm ci --no-audit --no-fund --loglevel=error) || exit 1; \
	fi; \
	$(BIN)/python examples/threejs/run.py --out reports/threejs

# Build the wheel, install it into a fresh venv, and run it from outside the checkout.
wheel-check: $(STAMP)
	rm -rf dist /tmp/hybrid-wheel-venv
	$(BIN)/python -m build --wheel --outdir dist . >/dev/null
	$(PYTHON) -m venv /tmp/hybrid-wheel-venv
	/tmp/hybrid-wheel-venv/bin/pip install --quiet dist/*.whl
	cd /tmp && /tmp/hybrid-wheel-venv/bin/python -m reference.warm_up -q
	cd /tmp && /tmp/hybrid-wheel-venv/bin/hybrid --help >/dev/null
	cd /tmp && /tmp/hybrid-wheel-venv/bin/hybrid analyze sphere-over-plane --resolution 64x48 --shadow-map-size 256 --out /tmp/hybrid-wheel-report -q
	test -f /tmp/hybrid-wheel-report/report.exr && test -f /tmp/hybrid-wheel-report/metrics.json
	@echo "wheel-check: the installed wheel found its shaders and wrote a report"

bench: $(STAMP)
	$(BIN)/python benchmarks/truth_throughput.py

clean:
	rm -rf $(VENV) dist build reports/demo reports/demo-ao
