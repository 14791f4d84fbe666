"""plant_sim: the amb_core plant of the scenario (the beam, or the axes of a bearing rig) as a
ROS 2 node, in one of two timing modes.

lockstep (default): publish the sensors of sample k (and /clock = k Ts), wait for the command
that answers k, hold it over one sample while the plant integrates, publish k+1. A wall-clock
watchdog re-publishes sample k when its command does not come within `stall_timeout` seconds
(DDS was seen here to stall a ring for 50-250 ms about once per 20-40k steps) and gives up after
`max_stall_retries` re-publications with exit status 3.

free_running: a tick every 1/rate_hz seconds of wall time applies the latest command, integrates
one sample and publishes the next. The plant still advances Ts of model time per tick, so the
model runs at Ts * rate_hz of real time while the loop timing is real. The ticks start once the
loop has closed: sample 0 is published and answered as in lockstep (with the watchdog), so that
a subscriber whose side of the DDS match completes after the first messages went out (the
middleware then repairs them only at the writer's next heartbeat, 100 ms here; seen here as up to
140 ticks without a command) costs the start, not the loop's counts. A tick that finds the
command answering the sample before it is on time; a command that comes after that tick is
late (the tick applied an older one), one that never comes missing (amb_core.timing.LoopTiming).
A tick whose newest command answers a sample more than `max_command_age` samples back applies
the safe command instead (the bias operating point of the beam, 0 V for a bearing's converters)
and counts it: a stalled or backlogged estimator or controller must not steer the plant with
what it computed from measurements that old. The command is applied again as soon as a fresh
one comes.
Period, period error, sensor-to-command latency and the counts go to /diagnostics; in either
mode also the samples so far with the iron saturated, a coil at the amplifier's voltage limit,
the beam or rotor on a touchdown stop (amb_core.beam.metrics.SaturationMonitor,
amb_core.hybrid.metrics.AxisLimitMonitor).

Both modes report samples_per_s from the loop closing (sample 0 answered) to the last command.

With `wait_for_recorder` the plant starts only once the recorder has discovered every
per-sample topic (/amb/recorder/progress >= -1). In lockstep with `max_recorder_lag` > 0 it holds
the next sample while the recorder is more than that many samples behind, so a long run loses
nothing.

Parameters (besides those of every graph node, amb_ros.graph_node): rate_hz, tick_spin [s] (free-running:
poll the clock for this long before each tick instead of sleeping), max_command_age [samples]
(free-running, 0 = no limit), stall_timeout [s],
max_stall_retries, wait_for_subscribers (subscribers of /amb/angle, or /amb/position, to wait for before sample 0),
wait_for_nodes (comma-separated names of nodes that must subscribe to that topic or publish the
command before sample 0; empty = any),
publish_clock, wait_for_recorder, max_recorder_lag (samples, 0 = no recorder back-pressure).
"""
from __future__ import annotations

import os
import sys
import threading
import time

from rosgraph_msgs.msg import Clock
from std_msgs.msg import Int64

from amb_core.config import ConfigError
from amb_core.timing import STALE_SAMPLES, LoopTiming, wait_until
from amb_interfaces import msg as amb_msg
from amb_ros.graph_node import GraphNode
from amb_ros.messages import Rejected
from amb_ros.node_main import main_for
from amb_ros.qos import GRAPH_QOS
from amb_ros.scheduling import tick_spin_problem
from amb_ros.topics import CLOCK_TOPIC, RECORDER_PROGRESS_TOPIC

EXIT_STALLED = 3
PROGRESS_PERIOD_S = 2.0
RECORDER_DRAIN_S = 10.0


class PlantSimNode(GraphNode):
    def __init__(self):
        super().__init__("plant_sim")
        self.tick_spin = float(self.declare_parameter("tick_spin", 0.0).value)
        if tick_spin_problem(self.tick_spin, self.rate_hz):
            raise ConfigError("<ros parameters>", "plant_sim.tick_spin", tick_spin_problem(self.tick_spin, self.rate_hz))
        self.max_command_age = int(self.declare_parameter("max_command_age", STALE_SAMPLES).value)
        if self.max_command_age < 0:
            raise ConfigError("<ros parameters>", "plant_sim.max_command_age",
                              f"must be 0 (no limit) or a number of samples, got {self.max_command_age}")
        self.stall_timeout = self.declare_parameter("stall_timeout", 0.2).value
        self.max_retries = self.declare_parameter("max_stall_retries", 25).value
        self.wait_for = self.declare_parameter("wait_for_subscribers", 1).value
        self.wait_for_nodes = {n.strip() for n in str(self.declare_parameter("wait_for_nodes", "").value).split(",")
                               if n.strip()}
        self.publish_clock = self.declare_parameter("publish_clock", True).value
        self.max_recorder_lag = int(self.declare_parameter("max_recorder_lag", 0).value)
        self.wait_for_recorder = bool(self.declare_parameter("wait_for_recorder", False).value)
        self.recorder_progress = -2     # -2: recorder not ready (or none heard of yet)
        self.held: int | None = None    # sample waiting for the recorder to catch up
        self.held_since = 0.0
        self.plant = self.profile.simulation()
        self.last_step = self.profile.steps
        self.step = -1                 # sample published last; -1 before the start
        self.applied = -1              # lockstep: sample whose command was applied last
        self.started = False
        self.retries = 0
        self.last_publish = 0.0
        self.last_progress = time.monotonic()
        self.pubs = {name: self.create_publisher(getattr(amb_msg, t), self.topic(name), GRAPH_QOS)
                     for name, t in self.profile.sensor_topics.items()}
        self.pubs[CLOCK_TOPIC] = self.create_publisher(Clock, CLOCK_TOPIC, GRAPH_QOS)
        self.command_topic = self.topic(self.command.topic)
        self.create_subscription(self.command.msg_class, self.command_topic, self.on_command, self.input_qos)
        if self.max_recorder_lag > 0 or self.wait_for_recorder:
            self.create_subscription(Int64, self.topic(RECORDER_PROGRESS_TOPIC), self.on_recorder_progress, GRAPH_QOS)
        self.outbox: list = []
        # free-running state, shared between the tick thread and the executor's callbacks
        self.lock = threading.Lock()
        self.latest: tuple[int, list[float]] | None = None
        self.publish_times: dict[int, float] = {}
        self.timing = LoopTiming(1.0 / self.rate_hz, self.max_command_age)
        self.ticker: threading.Thread | None = None
        self.run_start: float | None = None     # wall time the command of sample 0 came (the loop closed)
        self.samples_per_s = float("nan")
        self.create_timer(0.02, self.watchdog)

    def diagnostic_values(self) -> dict[str, str]:
        values = {"step": str(self.step), "last_step": str(self.last_step), "mode": self.mode,
                  "samples_per_s": f"{self.samples_per_s:.6g}"}
        values.update({k: str(v) for k, v in self.plant.diagnostic_counts().items()})
        if self.free_running:
            with self.lock:
                summary = self.timing.summary()
            values.update({k: f"{v:.6g}" for k, v in summary.items()})
            values["rate_hz"] = f"{self.rate_hz:g}"
            values["max_command_age"] = str(self.max_command_age)
        return values

    def graph_ready(self) -> bool:
        """Sample 0 may go out: enough subscribers of the first sensor topic, a command publisher,
        the recorder ready if waited for, and every node named in `wait_for_nodes` subscribed to
        the first sensor topic or publishing the command (so that a stray subscriber or publisher
        on the domain cannot start the run before the graph's own nodes are there)."""
        first = self.topic(self.profile.first_sensor_topic)
        if not (self.pubs[self.profile.first_sensor_topic].get_subscription_count() >= self.wait_for
                and self.count_publishers(self.command_topic) >= 1
                and (not self.wait_for_recorder or self.recorder_progress >= -1)):
            return False
        if not self.wait_for_nodes:
            return True
        present = ({i.node_name for i in self.get_subscriptions_info_by_topic(first)}
                   | {i.node_name for i in self.get_publishers_info_by_topic(self.command_topic)})
        return self.wait_for_nodes <= present

    def publish_sample(self, k: int) -> None:
        """Publish the messages of sample k as they are built (the estimator's or controller's inputs first),
        and keep them, so that a re-publication (the watchdog) sends the same values."""
        self.step = k
        self.outbox = []
        for topic, msg in self.plant.messages(k, self.publish_clock):
            self.publish(self.pubs[topic], topic, msg, k)
            self.outbox.append((self.pubs[topic], msg))
        self.last_publish = time.monotonic()

    def send_outbox(self) -> None:
        for pub, msg in self.outbox:
            pub.publish(msg)
        self.last_publish = time.monotonic()

    def on_command(self, msg) -> None:
        """Acceptance (docs/topics.md): a command answers a sample already published, so a
        step past the newest sample is refused; lockstep takes only the command of the sample
        it holds, free-running any newer than the newest it has."""
        self.input_came()
        k = msg.step
        self.trace.mark("in", self.command.topic, k)
        if not self.started or self.exit_code is not None:
            return
        if k > self.step:
            self.reject("commands", f"command for sample {k}, which is not published yet (newest {self.step})",
                        "future-step")
            return
        if not self.free_running and (k != self.step or k == self.applied):
            # another sample's, or a second copy of the one applied (while the next sample is
            # held for the recorder, the plant still stands at k)
            self.counts["stale or duplicate commands"] += 1
            return
        try:
            u = self.command_values(msg)
        except Rejected as exc:
            # never applied: lockstep holds its sample (the watchdog re-publishes), free-running
            # keeps the last good command
            self.reject("commands", str(exc))
            return
        if self.run_start is None:      # the first command taken answers sample 0: the loop has closed
            self.run_start = time.monotonic()
        if self.free_running:
            self.on_free_running_command(k, u)
            return
        self.retries = 0
        self.applied = k
        self.trace.mark("work_start", "step", self.step)
        self.plant.step(u)
        self.trace.mark("work_end", "step", self.step)
        if self.step >= self.last_step:
            self.complete()
            return
        if self.max_recorder_lag > 0 and self.step + 1 - max(self.recorder_progress, -1) > self.max_recorder_lag:
            self.held, self.held_since = self.step + 1, time.monotonic()
            self.counts["holds for the recorder"] += 1
            return
        self.publish_sample(self.step + 1)
        self.answer_sent()
        self.report_progress()

    def on_recorder_progress(self, msg) -> None:
        self.recorder_progress = msg.data
        if self.held is not None and self.held - msg.data <= self.max_recorder_lag // 2:
            self.release_held()

    def release_held(self) -> None:
        k, self.held = self.held, None
        self.publish_sample(k)
        self.report_progress()

    def complete(self) -> None:
        """The command of the last sample is in (free-running: its tick has come): report the
        rate of the samples after the loop closed and end."""
        wall = time.monotonic() - self.run_start
        self.samples_per_s = self.last_step / wall if wall > 0 else float("nan")
        self.get_logger().info(f"run complete: {self.last_step + 1} samples, {self.last_step} of them in {wall:.2f} s "
                               f"after sample 0 was answered ({self.samples_per_s:.0f} samples/s)")
        if self.counts["holds for the recorder"]:
            self.get_logger().info(f"held the next sample {self.counts['holds for the recorder']} times for the "
                                   f"recorder; {self.counts['recorder back-pressure timeouts']} of the holds went on "
                                   f"after {self.stall_timeout:g} s without it catching up")
        self.finish(0)

    def on_free_running_command(self, step: int, u: list[float]) -> None:
        now = time.monotonic()
        with self.lock:
            sent = self.publish_times.pop(step, None)
            if sent is not None:
                self.timing.answered(step, now - sent)
            if self.latest is None or step > self.latest[0]:
                self.latest = (step, u)
            else:
                self.counts["stale or duplicate commands"] += 1
        if self.ticker is None:     # sample 0 is answered: the loop has closed, the clock starts
            self.ticker = threading.Thread(target=self.free_run, name="plant_ticks", daemon=True)
            self.ticker.start()

    def report_progress(self) -> None:
        now = time.monotonic()
        if now - self.last_progress >= PROGRESS_PERIOD_S:
            self.last_progress = now
            print(f"plant_sim: sample {self.step}/{self.last_step}", file=sys.stderr, flush=True)

    def watchdog(self) -> None:
        if self.exit_code is not None:
            return
        if not self.started:
            if self.graph_ready():
                self.started = True
                self.publish_sample(0)     # free-running: the ticks start once it is answered
            return
        if self.held is not None:
            # a recorder that stopped counting (it lost a sample, or died) must not stall the run:
            # go on after one stall timeout and say so; the bag check will show what is missing
            if time.monotonic() - self.held_since > self.stall_timeout:
                self.counts["recorder back-pressure timeouts"] += 1      # said once, at the end
                self.release_held()
            return
        if self.ticker is not None or time.monotonic() - self.last_publish < self.stall_timeout:
            return
        self.retries += 1
        self.counts["stall re-publications"] += 1
        if self.retries > self.max_retries:
            self.get_logger().error(f"no command for sample {self.step} after {self.max_retries} re-publications "
                                    f"({self.max_retries * self.stall_timeout:.1f} s): giving up")
            self.finish(EXIT_STALLED)
            return
        self.send_outbox()

    def free_run(self) -> None:
        """Tick thread: absolute deadlines (no drift). It sleeps until `tick_spin` seconds before
        the deadline and polls the clock for the rest (amb_core.timing.wait_until; tick_spin = 0
        sleeps only and costs nothing, see docs/performance.md for what each buys). Under
        SCHED_FIFO (`realtime_priority`) the tick thread runs one priority above the graph's
        other real-time threads: it is the rig's clock, and a tick must not wait for an
        estimator or controller thread that happens to hold a core."""
        if self.realtime:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(min(99, self.realtime_priority + 1)))
        period = 1.0 / self.rate_hz
        last_tick = time.monotonic()        # the command of sample 0 has just come
        deadline = last_tick + period
        while self.exit_code is None:
            wait_until(deadline, self.tick_spin)
            tick_start = time.perf_counter()
            self.trace.mark("tick", "tick", self.step + 1)
            now = time.monotonic()
            deadline += period
            with self.lock:
                latest_step, u = self.latest     # set before this thread started
                if not self.timing.tick(now - last_tick, latest_step, self.step):
                    u = self.safe_command
            last_tick = now
            self.trace.mark("work_start", "step", self.step)
            self.plant.step(u)
            self.trace.mark("work_end", "step", self.step)
            if self.step >= self.last_step:
                self.complete()
                return
            with self.lock:
                self.publish_times[self.step + 1] = time.monotonic()
                self.publish_times.pop(self.step - 1000, None)
            self.publish_sample(self.step + 1)
            self.answer_sent(tick_start)
            self.report_progress()

    def drain(self, executor) -> None:
        """After a complete run with a recorder waited for: first wait (at most RECORDER_DRAIN_S)
        until the recorder has every sample, since what it has not taken yet leaves with this
        process's writers; then the acknowledgements of every node (GraphNode.drain)."""
        if self.wait_for_recorder and self.exit_code == 0:
            deadline = time.monotonic() + RECORDER_DRAIN_S
            while self.recorder_progress < self.last_step and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
            if self.recorder_progress < self.last_step:
                self.get_logger().warning(f"the recorder is at sample {self.recorder_progress} of {self.last_step} "
                                          f"after {RECORDER_DRAIN_S:g} s; the bag lacks the rest")
        super().drain(executor)

    def close(self) -> None:
        self.exit_code = self.exit_code if self.exit_code is not None else 0
        if self.ticker is not None:
            self.ticker.join(timeout=2.0)


main = main_for(PlantSimNode)
