"""Benchmark scripts: run as modules, e.g. ``.venv/bin/python -m benchmarks.plant_speed``."""
