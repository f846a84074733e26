"""The drape solver before the cloth engine (projected Newton + ipctk barriers), frozen as bench.drape's baseline.

Nothing in the product imports it; it is here so the benchmark can time the old way in the same run.
"""
