"""Drape tests (a package so its module names do not clash with other folders\x27 tests)."""
