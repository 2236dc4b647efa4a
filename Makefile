# Two commands do all the set-up: `make run` (the paper's experiment) and `make test`.
PYTHON ?= $(shell command -v python3.11 2>/dev/null || ls /root/.pyenv/versions/3.11*/bin/python3.11 2>/dev/null | head -n 1 || echo python3.11)
VENV   := .venv
STAMP  := $(VENV)/.installed

.PHONY: run test lint bench clean

$(STAMP): pyproject.toml
	@command -v $(PYTHON) >/dev/null || { echo "need $(PYTHON) on PATH"; exit 1; }
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --disable-pip-version-check -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(VENV)/bin/vines run

test: $(STAMP)
	bash scripts/test.sh

lint: $(STAMP)
	$(VENV)/bin/ruff check .

bench: $(STAMP)
	$(VENV)/bin/python -m benchmarks.run_all

clean:
	rm -rf $(VENV) build *.egg-info
