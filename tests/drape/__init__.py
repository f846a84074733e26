"""Drape tests (a package, so module names do not clash with other folders' tests)."""
