"""A full garbage collection in a process set up like the estimator node, with and without the
heap frozen first (amb_ros.scheduling.freeze_heap, which every node calls before its loop).

The process imports what the estimator node imports and builds its filter (rclpy, numpy,
scipy, python-control, numba and the kernels), then times gc.collect() (a full collection, as
the collector itself runs one now and then) REPEATS times; then it freezes the heap and times
the same again. Baseline, measured in the same run: the same with the imports of a bare rclpy
process only, in a child process. Prints medians [ms] and the number of objects tracked.

    python bench/gc_pause.py        (inside the environment, or via ./amb-hil bench)
"""
from __future__ import annotations

import gc
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "config" / "scenarios" / "beam_voltage.yaml"
REPEATS = 7


def full_collection_ms() -> float:
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        gc.collect()
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times)


def measure(label: str) -> None:
    before = full_collection_ms()
    objects = len(gc.get_objects())
    from amb_ros.scheduling import freeze_heap
    freeze_heap()
    after = full_collection_ms()
    print(f"{label:44s} {objects:8d} objects   full collection {before:7.2f} ms   after freeze_heap {after:6.2f} ms",
          flush=True)


def main() -> int:
    if sys.argv[1:] == ["--bare"]:
        import rclpy  # noqa: F401
        measure("bare rclpy process (baseline)")
        return 0
    subprocess.run([sys.executable, __file__, "--bare"], check=True)
    import rclpy  # noqa: F401
    from amb_core.beam.estimation import BeamEstimator
    from amb_ros.profiles import load_profile
    import amb_estimator_node.estimator  # noqa: F401
    profile = load_profile(SCENARIO)
    BeamEstimator("ekf_saturation", profile.design, profile.scenario.amplifier, profile.design.model.y_op)
    measure("estimator node's imports and filter")
    return 0


if __name__ == "__main__":
    sys.exit(main())
