"""Errors the pipeline raises on purpose; each carries a stable code and names what was wrong."""

from __future__ import annotations


class PipelineError(Exception):
    """Base class: ``code`` is stable (used by the service's job records), ``field`` names the input at fault."""

    code = "pipeline_error"

    def __init__(self, message: str, *, field: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.field = field

    def to_dict(self) -> dict[str, str | None]:
        return {"code": self.code, "message": self.message, "field": self.field}


class InvalidInput(PipelineError):
    """The caller's input (prompt, seed, preset, options, a garment file) is not what was expected."""

    code = "invalid_input"


class UnsupportedGarment(InvalidInput):
    """The prompt names no garment category the product can make."""

    code = "unsupported_garment"


class MissingArtifact(PipelineError):
    """A stage's input file was not produced by an earlier stage."""

    code = "missing_artifact"


class StageCanceled(PipelineError):
    """The job was canceled while this stage ran."""

    code = "canceled"


class OptionalDependencyMissing(PipelineError):
    """A feature needs a package (or model folder) that is not installed; raised only when the feature is used."""

    code = "dependency_missing"
