"""Main loop shared by every AMB HIL node: one process, one node, the events executor.

The events executor ran lockstep rings 2-3x faster than SingleThreadedExecutor.spin_once here
(see ../shared/TOOLCHAIN.md, bench/). SIGINT and SIGTERM end the loop cleanly: the node's
`drain()` and `close()` run (the recorder takes what is still in flight and finishes its file) and the process exits with the node's
exit code. A configuration error prints one line and exits with status 2.
"""
from __future__ import annotations

import signal
import sys

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.signals import SignalHandlerOptions

from amb_core.config import EXIT_CONFIG, ConfigError

from .scheduling import freeze_heap



def run_node(node_class, argv=None) -> int:
    rclpy.init(args=argv if argv is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = {"signal": None}

    def on_signal(signum, _frame):
        stop["signal"] = signum

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    node = None
    try:
        try:
            node = node_class()
        except ConfigError as exc:
            print(f"{node_class.__name__}: error: {exc}", file=sys.stderr, flush=True)
            return EXIT_CONFIG
        executor = EventsExecutor()
        executor.add_node(node)
        node.set_scheduling()
        freeze_heap()
        while stop["signal"] is None and node.exit_code is None:
            executor.spin_once(timeout_sec=0.1)
        node.drain(executor)
        return node.exit_code or 0
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()


def main_for(node_class):
    def main(argv=None) -> None:
        sys.exit(run_node(node_class, argv))
    return main
