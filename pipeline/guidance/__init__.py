"""Guidance for the Gaussian stage (paper §3.2) and the texture stage (§3.4), chosen by name.

``registry.GUIDANCE`` lists the plug-ins; ``base.Guidance`` is the contract every one fulfils.
"""
