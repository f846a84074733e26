"""The user's own capture (a 3D Gaussian splat of a real garment) as guidance: read, crop, align, render."""
