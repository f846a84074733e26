"""GarmentDreamer as a plain library: prompt -> spec -> template -> ... -> exports.

Runs without the service: ``garmentdreamer generate`` or ``python -m pipeline generate``.
"""

__version__ = "0.1.0"
