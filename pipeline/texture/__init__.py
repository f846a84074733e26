"""Texture stage (paper §3.4): a neural texture field fitted to the Gaussian renders, baked into xatlas UVs."""
