"""Normal estimation for the deformer's normal loss (paper §3.3, Metric3D there), behind one interface.

``embedded`` (default) takes the normals rendered from the Gaussians; ``marigold`` runs diffusers' Marigold
normals pipeline from a local folder on the RGB views. Both return world-space unit normals per pixel.
"""
