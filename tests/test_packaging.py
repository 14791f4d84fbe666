"""The colcon workspace installs every package where ROS 2 tools look for it."""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix, get_package_share_directory

PACKAGES = ["amb_interfaces", "amb_core", "amb_plant_node", "amb_estimator_node", "amb_controller_node", "amb_bringup"]


@pytest.mark.parametrize("package", PACKAGES)
def test_package_is_in_the_ament_index(package):
    assert (Path(get_package_share_directory(package)) / "package.xml").is_file()


def test_executables_sit_where_ros2_run_finds_them():
    exe = Path(get_package_prefix("amb_bringup")) / "lib" / "amb_bringup" / "amb_hil"
    assert exe.is_file() and os.access(exe, os.X_OK)
    out = subprocess.run([str(exe), "--help"], capture_output=True, text=True, env=dict(os.environ), timeout=60)
    assert out.returncode == 0 and "design" in out.stdout and "sim" in out.stdout


def test_amb_core_imports_no_ros():
    """amb_core is pure Python: importing all of it must not pull rclpy in."""
    code = ("import sys, pkgutil, importlib, amb_core\n"
            "[importlib.import_module(m.name) for m in pkgutil.walk_packages(amb_core.__path__, 'amb_core.')]\n"
            "print(any(k.startswith('rclpy') for k in sys.modules))")
    out = subprocess.run(["python", "-c", code], capture_output=True, text=True, env=dict(os.environ), timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"
