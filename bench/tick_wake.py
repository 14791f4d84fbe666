"""How late a 1 kHz tick wakes: amb_core.timing.wait_until with poll margins 0 (sleep only),
0.1, 0.2 and 0.4 ms, under ordinary scheduling and SCHED_FIFO with 1 ns timer slack (what
plant_sim's `realtime_priority` gives its tick thread). Each variant runs in its own process,
5000 ticks, on an otherwise idle machine; prints lateness p50/p99/p99.9/max and the share of a
core the variant used. Baseline: the sleep-only tick under ordinary scheduling, same run.

    ./amb-hil bench            (or: python bench/tick_wake.py inside the environment)
"""
from __future__ import annotations

import json
import subprocess
import sys
import time

TICKS, PERIOD = 5000, 1e-3
MARGINS_S = (0.0, 1e-4, 2e-4, 4e-4)
PRIORITY = 50


def measure(margin: float, priority: int) -> dict:
    from amb_core.timing import wait_until
    from amb_ros.scheduling import make_process_realtime
    refused = make_process_realtime(priority) if priority else ""
    late = []
    cpu0, wall0 = time.process_time(), time.monotonic()
    deadline = wall0 + PERIOD
    for _ in range(TICKS):
        wait_until(deadline, margin)
        late.append(time.monotonic() - deadline)
        deadline += PERIOD
    cpu = (time.process_time() - cpu0) / (time.monotonic() - wall0)
    late.sort()
    at = lambda q: late[min(len(late) - 1, int(q * len(late)))] * 1e6  # noqa: E731
    return {"refused": refused, "p50": at(0.5), "p99": at(0.99), "p999": at(0.999), "max": late[-1] * 1e6, "cpu": cpu}


def main() -> int:
    if len(sys.argv) == 3:        # child: one variant
        print(json.dumps(measure(float(sys.argv[1]), int(sys.argv[2]))))
        return 0
    print(f"tick wake-up lateness, {TICKS} ticks at {1 / PERIOD:g} Hz, one process per variant [us]:")
    print(f"  {'scheduling':22s} {'poll [ms]':>9s} {'p50':>7s} {'p99':>7s} {'p99.9':>7s} {'max':>7s} {'core':>6s}")
    for priority in (0, PRIORITY):
        for margin in MARGINS_S:
            out = subprocess.run([sys.executable, __file__, str(margin), str(priority)], capture_output=True,
                                 text=True, timeout=120).stdout
            r = json.loads(out.strip().splitlines()[-1])
            label = "ordinary" if not priority else (f"SCHED_FIFO {priority}" if not r["refused"] else "FIFO refused")
            print(f"  {label:22s} {margin * 1e3:9.1f} {r['p50']:7.1f} {r['p99']:7.1f} {r['p999']:7.1f} "
                  f"{r['max']:7.1f} {r['cpu']:6.0%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
