"""Default locations inside the repository."""
from __future__ import annotations

import os
from pathlib import Path


def repo_root() -> Path:
    return Path(os.environ.get("AMB_HIL_ROOT", Path(__file__).resolve().parents[3]))


def default_setups() -> Path:
    return repo_root() / "config" / "setups" / "beam_lq.yaml"


def scenario_file(name: str) -> Path:
    """config/scenarios/<name>.yaml."""
    return repo_root() / "config" / "scenarios" / f"{name}.yaml"
