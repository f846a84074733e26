"""The Gaussian stage (paper §3.2): 3D Gaussians grown around the template under a guidance, then rendered from
the paper's 24 views as the RGB, mask and normal guidance of the deformer. ``stage.run_splats`` is the entry."""
