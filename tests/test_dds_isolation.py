"""DDS stays on this host: with the project's Fast DDS profile a graph node binds its
participant's sockets to loopback, so a participant on another network interface cannot
discover it, even one that names the node's host as its peer. The test builds that other host
itself: a network namespace joined to this one by a veth pair of its own (no other address is
ever sent to). Without the profile, the same participant does discover the node: the check can
fail."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from amb_bringup.graph_run import graph_environment
from helpers import ROOT

PUBLISHER = textwrap.dedent("""
    import sys, time, rclpy
    from std_msgs.msg import Int64
    rclpy.init()
    node = rclpy.create_node("isolated_talker")
    pub = node.create_publisher(Int64, "/amb_isolation", 10)
    end = time.monotonic() + float(sys.argv[1])
    while time.monotonic() < end:
        pub.publish(Int64(data=7))
        rclpy.spin_once(node, timeout_sec=0.05)
""")
# The other host's participant: UDP only, as on a host of its own (a namespace shares this
# host's /dev/shm, which no other host could reach)
REMOTE_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor><transport_id>udp</transport_id><type>UDPv4</type></transport_descriptor>
  </transport_descriptors>
  <participant profile_name="remote" is_default_profile="true">
    <rtps><userTransports><transport_id>udp</transport_id></userTransports>
    <useBuiltinTransports>false</useBuiltinTransports></rtps>
  </participant>
</profiles>
"""
LISTENER = textwrap.dedent("""
    import sys, time, rclpy
    from std_msgs.msg import Int64
    rclpy.init()
    node = rclpy.create_node("remote_listener")
    got = []
    node.create_subscription(Int64, "/amb_isolation", lambda m: got.append(m.data), 10)
    end = time.monotonic() + float(sys.argv[1])
    while time.monotonic() < end and not got:
        rclpy.spin_once(node, timeout_sec=0.05)
    print("heard" if got else "silent")
""")


@pytest.fixture
def other_host():
    """(namespace name, this host's address on the veth, the namespace's address)."""
    tag = os.getpid() % 10000
    ns, host_if, ns_if = f"ambhil{tag}", f"ambh{tag}", f"ambn{tag}"
    subnet = 100 + os.getpid() % 100
    host_ip, ns_ip = f"10.231.{subnet}.1", f"10.231.{subnet}.2"

    def ip(*args):
        subprocess.run(["ip", *args], check=True, capture_output=True)
    ip("netns", "add", ns)
    try:
        ip("link", "add", host_if, "type", "veth", "peer", "name", ns_if)
        ip("link", "set", ns_if, "netns", ns)
        ip("addr", "add", f"{host_ip}/30", "dev", host_if)
        ip("link", "set", host_if, "up")
        ip("netns", "exec", ns, "ip", "addr", "add", f"{ns_ip}/30", "dev", ns_if)
        ip("netns", "exec", ns, "ip", "link", "set", ns_if, "up")
        ip("netns", "exec", ns, "ip", "link", "set", "lo", "up")
        yield ns, host_ip, ns_ip
    finally:
        subprocess.run(["ip", "link", "del", host_if], capture_output=True)
        subprocess.run(["ip", "netns", "del", ns], capture_output=True)


def heard_from_the_other_host(other_host, tmp_path, with_profile: bool) -> bool:
    """Whether a participant in the namespace, with this host's veth address as its static peer,
    receives what a node here publishes (within 8 s: discovery there takes well under one)."""
    ns, host_ip, _ = other_host
    domain = str(200 + os.getpid() % 30 + with_profile)
    remote_profile = tmp_path / "remote.xml"
    remote_profile.write_text(REMOTE_PROFILE)
    env = graph_environment()
    env["ROS_DOMAIN_ID"] = domain
    if not with_profile:
        env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
    talker = subprocess.Popen([sys.executable, "-c", PUBLISHER, "20"], env=env, cwd=ROOT)
    try:
        remote = dict(os.environ, ROS_DOMAIN_ID=domain, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                      ROS_STATIC_PEERS=host_ip, FASTRTPS_DEFAULT_PROFILES_FILE=str(remote_profile))
        out = subprocess.run(["ip", "netns", "exec", ns, sys.executable, "-c", LISTENER, "8"], env=remote,
                             capture_output=True, text=True, timeout=60, cwd=ROOT)
        assert out.returncode == 0, out.stderr
        return out.stdout.strip().endswith("heard")
    finally:
        talker.kill()
        talker.wait()


def test_a_node_with_the_project_profile_cannot_be_discovered_from_another_interface(other_host, tmp_path):
    assert graph_environment()["FASTRTPS_DEFAULT_PROFILES_FILE"].endswith("config/dds/fastdds_profiles.xml")
    assert heard_from_the_other_host(other_host, tmp_path, with_profile=False)   # the control: reachable without it
    assert not heard_from_the_other_host(other_host, tmp_path, with_profile=True)


def test_a_rig_spread_over_hosts_gets_the_profile_without_the_loopback_limit(monkeypatch):
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    monkeypatch.delenv("FASTRTPS_DEFAULT_PROFILES_FILE", raising=False)
    assert graph_environment()["FASTRTPS_DEFAULT_PROFILES_FILE"].endswith("config/dds/fastdds_network.xml")
    monkeypatch.setenv("FASTRTPS_DEFAULT_PROFILES_FILE", "/rig/own.xml")     # the user's own replaces ours
    assert graph_environment()["FASTRTPS_DEFAULT_PROFILES_FILE"] == "/rig/own.xml"
