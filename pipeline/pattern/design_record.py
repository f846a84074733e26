"""spec.json's ``design``: the garment's construction as the parse stage fills it from the prompt and the job's seed,
with the body it is cut for; and the template stage's reading of it back.

In spec.json, ``design`` holds GarmentDesign's fields (as metrics.json's ``template.design`` and pattern.json show
them) and two more: ``seed``, the job seed the design's variation was drawn with, and ``body``, the anny body it is
cut for (``{"shape": {...}, "reference": true|false}``). The design's notes are also merged into spec.json's
``notes``, so a reader of ``notes`` sees everything the prompt asked for that the garment does not have.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pipeline.body.shape import BodyShape
from pipeline.errors import InvalidInput
from pipeline.parse.spec import GarmentSpec
from pipeline.pattern.design import GarmentDesign

DESIGN_KEY = "design"
WHERE = "spec.design"
"""How errors name the design's fields (``spec.design.<field>``)."""


@dataclass(frozen=True)
class CutFor:
    """Which body a design is cut for. Its tape measurements are not here: the parse stage does not build the body
    (an anny build needs torch and takes tens of seconds on a cold cache, for a stage that otherwise reads words);
    the template stage measures that body and writes the figures it cut with in pattern.json's ``measurements``."""

    shape: BodyShape
    """The anny phenotype: the job's ``body`` option, or anny's average adult when the job names none."""
    reference: bool
    """True when the job named no body (the reference body every garment is also previewed on)."""

    def to_dict(self) -> dict[str, Any]:
        return {"shape": self.shape.to_dict(), "reference": self.reference}

    @classmethod
    def of_job(cls, shape: BodyShape | None) -> "CutFor":
        """The body of a job whose ``body`` option gave ``shape`` (None: the reference body)."""
        return cls(shape=BodyShape() if shape is None else shape, reference=shape is None)

    @classmethod
    def from_dict(cls, data: Any) -> "CutFor":
        where = f"{WHERE}.body"
        if not isinstance(data, Mapping) or set(data) != {"shape", "reference"}:
            raise InvalidInput(f"{where}: expected {{\"shape\": {{...}}, \"reference\": true|false}}, got {data!r}",
                               field=where)
        if not isinstance(data["reference"], bool):
            raise InvalidInput(f"{where}.reference: expected true or false, got {data['reference']!r}",
                               field=f"{where}.reference")
        if not isinstance(data["shape"], Mapping):
            raise InvalidInput(f"{where}.shape: expected a JSON object, got {data['shape']!r}", field=f"{where}.shape")
        try:
            shape = BodyShape.from_dict(dict(data["shape"]))
        except InvalidInput as exc:
            # BodyShape names its fields as the job's option does (body.weight); here they sit deeper in spec.json
            name = f"{where}.shape" + (exc.field[len("body"):] if exc.field else "")
            raise InvalidInput(f"{name}: {exc.message.partition(': ')[2]}", field=name) from None
        return cls(shape=shape, reference=data["reference"])


def merged_notes(spec: GarmentSpec, design: GarmentDesign) -> tuple[str, ...]:
    """The parser's notes, then the design's (each once, in order)."""
    return tuple(dict.fromkeys((*spec.notes, *design.notes)))


def spec_json_with_design(spec: GarmentSpec, design: GarmentDesign, seed: int, cut_for: CutFor) -> str:
    """spec.json's text: the spec, its notes merged with the design's, and the design under ``design``."""
    data = spec.to_dict()
    data["notes"] = list(merged_notes(spec, design))
    data[DESIGN_KEY] = {**design.to_dict(), "seed": seed, "body": cut_for.to_dict()}
    return json.dumps(data, indent=2, ensure_ascii=False) + "\n"


def read_design(data: Mapping[str, Any], seed: int, cut_for: CutFor) -> GarmentDesign | None:
    """The design spec.json keeps, checked against the job that reads it; None for a spec.json written before the
    parse stage filled one (the caller builds it from the spec then).

    Raises InvalidInput naming the field when the design is malformed, or was drawn for another seed or cut for
    another body than the job's (the spec.json of another job: cutting it would not be this job's garment).
    """
    if DESIGN_KEY not in data:
        return None
    entry = data[DESIGN_KEY]
    if not isinstance(entry, Mapping):
        raise InvalidInput(f"{WHERE}: expected a JSON object, got {type(entry).__name__}", field=WHERE)
    for key in ("seed", "body"):
        if key not in entry:
            raise InvalidInput(f"{WHERE}.{key}: missing", field=f"{WHERE}.{key}")
    written_seed = entry["seed"]
    if isinstance(written_seed, bool) or not isinstance(written_seed, int):
        raise InvalidInput(f"{WHERE}.seed: expected a whole number, got {written_seed!r}", field=f"{WHERE}.seed")
    if written_seed != seed:
        raise InvalidInput(f"{WHERE}.seed: the design was drawn for seed {written_seed}, the job's seed is {seed} "
                           "(run the parse stage again for this seed)", field=f"{WHERE}.seed")
    written_body = CutFor.from_dict(entry["body"])
    if written_body != cut_for:
        raise InvalidInput(f"{WHERE}.body: the design is cut for {written_body.to_dict()}, the job's body is "
                           f"{cut_for.to_dict()} (run the parse stage again for this body)", field=f"{WHERE}.body")
    design = GarmentDesign.from_dict({k: v for k, v in entry.items() if k not in ("seed", "body")}, where=WHERE)
    if design.category != data.get("category"):
        raise InvalidInput(f"{WHERE}.category: the design is a {design.category}, spec.json's category is "
                           f"{data.get('category')!r}", field=f"{WHERE}.category")
    return design
