"""Drape and animate a garment on an anny body, penetration-free (paper §3.5): PBD fit, then IPC cloth simulation.

Entry points: ``drape.drape_garment`` (arrays in, frames + per-frame checks out), ``stage.run_drape`` (the optional
pipeline stage), ``cli`` (``garmentdreamer drape``).
"""
