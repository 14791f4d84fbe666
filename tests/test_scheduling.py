"""Scheduling of the graph's processes: a priority change reaches every thread (the middleware's
threads do most of a node's work), and bad scheduling options are refused with one line."""
from __future__ import annotations

import json
import os
import subprocess
import sys

from amb_ros.scheduling import ASYNC_SEND_THREAD_PREFIX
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
    name = open(f"/proc/self/task/{tid}/comm").read().strip()
    threads.append((int(fields[38]), int(fields[16]), name))
group = open("/proc/self/autogroup").read() if os.path.exists("/proc/self/autogroup") else ""
print(json.dumps({"refused": refused or "", "threads": threads, "autogroup": group}))
node.destroy_node()
rclpy.shutdown()
"""


def probe(action: str, value: int, own_session: bool = False) -> dict:
    proc = subprocess.run([sys.executable, "-c", PROBE, action, str(value)], capture_output=True, text=True,
                          timeout=60, env=dict(os.environ), start_new_session=own_session)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_lower_priority_reaches_every_thread_of_the_process():
    result = probe("nice", 7)
    assert len(result["threads"]) > 3                       # main thread plus the middleware's
    base = os.getpriority(os.PRIO_PROCESS, 0)
    assert all(nice == min(19, base + 7) for _, nice, _ in result["threads"]), result


def autogroup_nice(text: str) -> int | None:
    """The nice value in the text of /proc/<pid>/autogroup ("/autogroup-<id> nice <n>"); None
    for an empty text, which the kernel prints for a process in no autogroup of a session: one
    whose ancestors never started a session since the boot or the container's init, as a CI
    runner's processes may be."""
    return int(text.split()[-1]) if text.strip() else None


def test_lower_priority_lowers_the_autogroup_of_a_session_leader_only():
    # `amb-hil run` starts each node in a session, and so an autogroup, of its own: the
    # fair scheduler weighs autogroups against each other first, so a recorder's nice value
    # alone would not rank it below the other nodes
    leader = probe("nice", 7, own_session=True)
    member = probe("nice", 7)
    if not os.path.exists("/proc/self/autogroup"):     # a kernel without autogroups
        assert leader["autogroup"] == member["autogroup"] == ""
        return
    own_group = open("/proc/self/autogroup").read()
    assert autogroup_nice(leader["autogroup"]) == 7, leader     # a new session has a new autogroup
    # the group shared with the test process is left alone (or there is none to change)
    assert member["autogroup"] == own_group == open("/proc/self/autogroup").read(), (member, own_group)


def test_realtime_priority_reaches_every_thread_but_the_async_sender_or_is_refused_with_a_reason():
    result = probe("realtime", 7)
    policies = {policy for policy, _, _ in result["threads"]}
    if result["refused"]:                                    # no CAP_SYS_NICE / rtprio limit here
        assert "SCHED_FIFO 7 refused" in result["refused"] and os.SCHED_FIFO not in policies
        return
    # Fast DDS's asynchronous send thread stays ordinary (a spinning one shut everything else
    # out once); the receive and event threads, the main thread and the others become SCHED_FIFO
    by_kind = {name.startswith(ASYNC_SEND_THREAD_PREFIX): set() for _, _, name in result["threads"]}
    for policy, _, name in result["threads"]:
        by_kind[name.startswith(ASYNC_SEND_THREAD_PREFIX)].add(policy)
    assert by_kind[True] == {os.SCHED_OTHER}, result
    assert by_kind[False] == {os.SCHED_FIFO}, result
    assert any(name.startswith("dds.shm") or name.startswith("dds.udp") for _, _, name in result["threads"])


def test_bad_scheduling_options_give_one_line_and_exit_2():
    scenario = CONFIG / "scenarios" / "beam_voltage.yaml"
    for args, key in ((["--realtime-priority", "120"], "--realtime-priority"),
                      (["--tick-spin", "0.0004"], "--tick-spin"),
                      (["--free-running", "1000", "--tick-spin", "0.002"], "--tick-spin")):
        proc = amb_hil("params", scenario, *args)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and f"<command line>: {key}: " in lines[0], proc.stderr


SUPERVISOR_PROBE = """
import json, os, subprocess, sys
from amb_ros.scheduling import supervisor_priority
child = [sys.executable, "-c", "import os; print(os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)"]
with supervisor_priority(int(sys.argv[1])):
    inside = os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
    started = subprocess.run(child, capture_output=True, text=True).stdout.split()
print(json.dumps({"inside": inside, "child": [int(v) for v in started],
                  "after": (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)}))
"""


def test_supervisor_runs_above_the_graph_and_its_children_start_ordinary():
    proc = subprocess.run([sys.executable, "-c", SUPERVISOR_PROBE, "10"], capture_output=True, text=True,
                          timeout=60, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    ordinary = [os.SCHED_OTHER, 0]
    assert result["child"] == ordinary and result["after"] == ordinary, result
    policy, priority = result["inside"]
    if policy & ~os.SCHED_RESET_ON_FORK == os.SCHED_FIFO:
        assert priority == 12, result
    else:      # refused: no CAP_SYS_NICE / rtprio limit here, as the realtime test's probe shows
        assert [policy, priority] == ordinary and probe("realtime", 7)["refused"], result
