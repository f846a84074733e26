"""The reference body the garments are made for and fitted to (anny, MakeHuman CC0)."""

from pipeline.body.measure import BodyMeasurements
from pipeline.body.model import Body, load_body, signed_distance_to_body
from pipeline.body.shape import BodyShape

__all__ = ["Body", "BodyMeasurements", "BodyShape", "load_body", "signed_distance_to_body"]
