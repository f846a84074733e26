"""Garment templates (paper §3.1): a parametric, body-fitted, open garment mesh per category, with labelled
openings, built from an implicit garment volume, cut, remeshed and checked."""
