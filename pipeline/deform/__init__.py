"""Garment geometry deformer (paper §3.3): coarse mask stage, fine shading / normal / hole stage, remeshing."""
