"""The Khronos glTF-Validator, run through node on tools/validate_gltf.mjs (npm package gltf-validator)."""

from __future__ import annotations

import json
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pipeline.errors import OptionalDependencyMissing

REPO_ROOT = Path(__file__).resolve().parents[2]
VALIDATOR_SCRIPT = REPO_ROOT / "tools" / "validate_gltf.mjs"
VALIDATOR_TIMEOUT_S = 60.0


@dataclass(frozen=True)
class ValidationReport:
    """The validator's counts and messages (``messages``: its ``issues.messages`` list)."""

    errors: int
    warnings: int
    infos: int
    hints: int
    messages: tuple[dict[str, Any], ...]

    def codes(self, severity: int) -> list[str]:
        """Message codes of one severity (0 error, 1 warning, 2 info, 3 hint)."""
        return [m.get("code", "") for m in self.messages if m.get("severity") == severity]


def validator_available() -> bool:
    """True when node, the script and its npm package are all present."""
    return (
        shutil.which("node") is not None
        and VALIDATOR_SCRIPT.is_file()
        and (REPO_ROOT / "node_modules" / "gltf-validator").is_dir()
    )


def validate_gltf(path: Path) -> ValidationReport:
    """Validate one .glb/.gltf file; raises OptionalDependencyMissing when the validator is not installed."""
    if not validator_available():
        raise OptionalDependencyMissing(
            "glTF validation needs node and the npm package gltf-validator (run `npm ci` in the project root)"
        )
    done = subprocess.run(
        ["node", str(VALIDATOR_SCRIPT), str(path)],
        capture_output=True, text=True, timeout=VALIDATOR_TIMEOUT_S, cwd=REPO_ROOT, check=False,
    )
    if done.returncode not in (0, 1) or not done.stdout.strip():
        raise RuntimeError(f"glTF validator failed on {path.name} (exit {done.returncode}): {done.stderr.strip()}")
    issues = json.loads(done.stdout)["issues"]
    return ValidationReport(
        errors=int(issues["numErrors"]),
        warnings=int(issues["numWarnings"]),
        infos=int(issues["numInfos"]),
        hints=int(issues["numHints"]),
        messages=tuple(issues.get("messages", ())),
    )
