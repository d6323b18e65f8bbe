# Two commands do everything on a fresh machine (Debian/Ubuntu, Python 3.11, cmake, a C compiler):
#   make demo   set up if needed, then run the main job on its default scenarios
#   make test   set up if needed, then run the test suite
PY := .venv/bin/python

.PHONY: setup demo test bench clean
setup:
	python3 scripts/bootstrap.py

demo: setup
	.venv/bin/suspension_demo

test: setup
	$(PY) -m pytest

bench: setup
	for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf .venv build
