"""Every benchmark module imports against the current packages (they are not run here:
benchmarks are measured by hand, docs/benchmarks.md). The Siconos comparison needs Debian's
python3-siconos for the system python and is skipped where that is missing."""

from __future__ import annotations

import importlib
import pkgutil

import pytest

import benchmarks

MODULES = sorted(m.name for m in pkgutil.iter_modules(benchmarks.__path__))


@pytest.mark.parametrize("name", MODULES)
def test_benchmark_module_imports(name):
    if name == "plant_siconos":
        pytest.importorskip("siconos")
    importlib.import_module(f"benchmarks.{name}")
