"""Shared test helpers: repo paths, loading the paper's published figures, running amb-hil."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"
RIG = CONFIG / "rigs" / "beam_saturating.yaml"
SETUPS = CONFIG / "setups" / "beam_lq.yaml"


def paper000() -> dict:
    return yaml.safe_load((CONFIG / "reference" / "paper000.yaml").read_text())


def amb_hil(*args, cwd=None, timeout=300) -> subprocess.CompletedProcess:
    """Run the CLI in the current (already bootstrapped) environment; whole env passed on."""
    return subprocess.run([sys.executable, "-m", "amb_bringup.cli", *map(str, args)], cwd=cwd or ROOT,
                          capture_output=True, text=True, timeout=timeout, env=dict(os.environ))
