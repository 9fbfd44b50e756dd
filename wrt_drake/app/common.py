"""Helpers shared by the commands: finding scenario files, reporting errors."""

from __future__ import annotations

from pathlib import Path

from wrt_drake import resources
from wrt_drake.scenario import Scenario, load_scenario

DIAGRAMS_DIR = resources.diagrams_dir()
DEFAULT_SCENARIO = DIAGRAMS_DIR / "floating_can.yaml"


def load_cli_scenario(path: str | None) -> Scenario:
    """The scenario named on the command line: a path, or the name of a file in ``diagrams/``."""
    if path is None:
        return load_scenario(DEFAULT_SCENARIO)
    candidate = Path(path)
    if not candidate.exists() and (DIAGRAMS_DIR / path).exists():
        candidate = DIAGRAMS_DIR / path
    if not candidate.exists() and (DIAGRAMS_DIR / f"{path}.yaml").exists():
        candidate = DIAGRAMS_DIR / f"{path}.yaml"
    return load_scenario(candidate)
