"""Benchmarks: ``python -m bench.<name>`` prints a table, then one JSON line of figures (see BENCHMARKS.md)."""
