"""Step-response figures shared by the metrics of every rig."""
from __future__ import annotations

import numpy as np

SETTLING_BAND = 0.02      # settling: within 2% of the step size around the final value
FINAL_WINDOW = 0.1        # final value: mean over the last 10% of a test phase


def settling_time(t, y, final, band) -> float:
    """Time from t[0] after which y stays within +-band of final; nan if it never settles."""
    outside = np.nonzero(np.abs(y - final) > band)[0]
    if outside.size == 0:
        return 0.0
    if outside[-1] == len(y) - 1:
        return float("nan")
    return float(t[outside[-1] + 1] - t[0])


def tail(a: np.ndarray) -> np.ndarray:
    """The last FINAL_WINDOW share of a series (at least one sample)."""
    return a[-max(1, int(FINAL_WINDOW * len(a))):]


def overshoot_pct(y, final, size) -> float:
    """Largest excursion beyond the final value in the step's direction, in % of the step size."""
    excursion = (np.asarray(y) - final) * np.sign(size)
    return float(max(0.0, excursion.max()) / abs(size) * 100.0)
