"""CPU scheduling of the graph's processes and threads (Linux).

A node's work is spread over threads it does not create itself: the DDS middleware's receive,
event and watchdog threads do most of the per-message work. Linux keeps the nice value and the
scheduling policy per thread, and a new thread inherits them from the thread that creates it,
so a priority set on the main thread alone misses the middleware's threads, which already
exist once rclpy is initialised: every thread of the process has to be changed.
"""
from __future__ import annotations

import ctypes
import os

PR_SET_TIMERSLACK = 29   # prctl(2)


def _threads() -> list[int]:
    return [int(t) for t in os.listdir("/proc/self/task")]


def lower_process_priority(niceness: int) -> None:
    """Add `niceness` (> 0) to the nice value of every thread of this process, so that it only
    gets the CPU time that more important processes leave."""
    for tid in _threads():
        try:
            os.setpriority(os.PRIO_PROCESS, tid, min(19, os.getpriority(os.PRIO_PROCESS, tid) + niceness))
        except (ProcessLookupError, PermissionError):   # a thread that ended meanwhile
            pass


def make_current_thread_realtime(priority: int) -> str:
    """Run the calling thread under SCHED_FIFO at `priority` (1-99) with a timer slack of 1 ns,
    so its sleeps end on time instead of up to the default 50 us late and no ordinary thread
    delays it. Returns '' on success, else why not (e.g. no CAP_SYS_NICE and no rtprio limit):
    the thread then keeps its ordinary scheduling."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_TIMERSLACK, 1, 0, 0, 0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError) as exc:
        return f"SCHED_FIFO {priority} refused: {exc}"
    return ""
