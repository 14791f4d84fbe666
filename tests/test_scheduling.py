"""Scheduling of the graph's processes: a priority change reaches every thread (the middleware's
threads do most of a node's work), and bad scheduling options are refused with one line."""
from __future__ import annotations

import json
import os
import subprocess
import sys

from helpers import CONFIG, amb_hil

# starts a real rclpy node (so the DDS threads exist), changes the scheduling, and reports
# (policy, nice) of every thread as the kernel sees it (/proc/self/task/*/stat fields 19, 41)
PROBE = """
import json, os, sys, rclpy
from amb_ros.scheduling import lower_process_priority, make_process_realtime
rclpy.init()
node = rclpy.create_node("scheduling_probe")
action, value = sys.argv[1], int(sys.argv[2])
refused = make_process_realtime(value) if action == "realtime" else lower_process_priority(value)
threads = []
for tid in os.listdir("/proc/self/task"):
    fields = open(f"/proc/self/task/{tid}/stat").read().rsplit(")", 1)[1].split()
    threads.append((int(fields[38]), int(fields[16])))
print(json.dumps({"refused": refused or "", "threads": threads}))
node.destroy_node()
rclpy.shutdown()
"""


def probe(action: str, value: int) -> dict:
    proc = subprocess.run([sys.executable, "-c", PROBE, action, str(value)], capture_output=True, text=True,
                          timeout=60, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_lower_priority_reaches_every_thread_of_the_process():
    result = probe("nice", 7)
    assert len(result["threads"]) > 3                       # main thread plus the middleware's
    base = os.getpriority(os.PRIO_PROCESS, 0)
    assert all(nice == min(19, base + 7) for _, nice in result["threads"]), result


def test_realtime_priority_reaches_every_thread_or_is_refused_with_a_reason():
    result = probe("realtime", 7)
    policies = {policy for policy, _ in result["threads"]}
    if result["refused"]:                                    # no CAP_SYS_NICE / rtprio limit here
        assert "SCHED_FIFO 7 refused" in result["refused"] and os.SCHED_FIFO not in policies
    else:
        assert policies == {os.SCHED_FIFO}, result


def test_bad_scheduling_options_give_one_line_and_exit_2():
    scenario = CONFIG / "scenarios" / "beam_voltage.yaml"
    for args, key in ((["--realtime-priority", "120"], "--realtime-priority"),
                      (["--tick-spin", "0.0004"], "--tick-spin"),
                      (["--free-running", "1000", "--tick-spin", "0.002"], "--tick-spin")):
        proc = amb_hil("params", scenario, *args)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and f"<command line>: {key}: " in lines[0], proc.stderr
