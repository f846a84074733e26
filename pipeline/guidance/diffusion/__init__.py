"""Diffusion guidance (paper §3.2 and §3.4): SDS and VSD under a Stable Diffusion model read from a local folder.

diffusers, transformers and peft are imported only when this guidance is used (extra ``diffusion``).
"""
