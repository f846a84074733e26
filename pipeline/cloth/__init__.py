"""Cloth simulation on a real engine (paper §3.5): newton's Style3D solver behind one small interface.

``engine`` sets warp up (device, kernel cache); ``fabrics`` holds the physical parameters per material;
``piece`` turns a garment (a 3D surface or 2D panels) into the flat rest shape cloth is cut from; ``simulate``
steps a piece against a moving body; ``sew`` closes stitched panels into one garment; ``cusick`` measures drape.
"""
