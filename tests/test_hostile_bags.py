"""Bags are untrusted input: `report` and `replay` restore a bag's configuration attachments
into a temporary directory of their own, and an attachment's name must never choose where a
file is written. Each hostile bag here gets exit status 2 and one line, and nothing appears
outside the tool's temporary directory."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

from amb_bringup.bag import BagWriter
from amb_bringup.safe_files import checked_output_path, write_new_file
from amb_core.config import ConfigError
from helpers import CONFIG, ROOT

SCENARIO = (CONFIG / "scenarios" / "beam_voltage.yaml").read_bytes()


def hostile_bag(path, attachment_names):
    """A bag that names a scenario, carries it, and carries `attachment_names` besides."""
    with BagWriter(path, custom_data={"scenario": "beam_voltage.yaml"}) as bag:
        bag.attach("config/beam_voltage.yaml", SCENARIO)
        for name in attachment_names:
            bag.attach(name, b"written: where it must not be\n")


def run_with_tmpdir(tmp_dir, *args):
    """The CLI with its temporary files under `tmp_dir` (so a name that climbs out of the
    temporary directory lands in a place the test can look at)."""
    env = dict(os.environ, TMPDIR=str(tmp_dir))
    return subprocess.run([sys.executable, "-m", "amb_bringup.cli", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120, env=env)


def files_under(root):
    return sorted(p.relative_to(root) for p in root.rglob("*"))


@pytest.mark.parametrize("command", ["report", "replay"])
@pytest.mark.parametrize("kind", ["absolute", "climbing", "nested", "dot", "twice", "control"])
def test_an_attachment_name_never_chooses_where_a_file_is_written(tmp_path, command, kind):
    outside = tmp_path / "outside"
    outside.mkdir()
    tmp_dir = tmp_path / "a" / "b" / "tmp"      # the tool's temporary directories are made in here
    tmp_dir.mkdir(parents=True)
    name = {"absolute": f"config/{outside}/absolute.yaml",
            "climbing": "config/../../../climbed.yaml",
            "nested": "config/sub/nested.yaml",
            "dot": "config/..",
            "twice": "config/beam_voltage.yaml",
            "control": "config/new\nline.yaml"}[kind]
    bag = tmp_path / "hostile.mcap"
    hostile_bag(bag, [name])
    before = files_under(tmp_path)
    args = [command, bag] + (["--estimator", "steady_state"] if command == "replay" else [])
    proc = run_with_tmpdir(tmp_dir, *args)
    assert proc.returncode == 2, proc
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(bag) in lines[0] and "attachments" in lines[0] and "Traceback" not in proc.stderr, lines
    assert files_under(tmp_path) == before        # nothing written anywhere, temporary files removed


def test_attachments_outside_the_configuration_prefix_are_never_written(tmp_path):
    """Other tools may attach their own records; the project writes none of them to disk, so the
    bag is read as usual (here: it lacks the rig file the scenario names, and says so)."""
    tmp_dir = tmp_path / "tmp"
    tmp_dir.mkdir()
    bag = tmp_path / "other.mcap"
    hostile_bag(bag, [f"{tmp_path}/elsewhere.yaml", "../../up.yaml"])
    proc = run_with_tmpdir(tmp_dir, "report", bag)
    assert proc.returncode == 2
    assert "the scenario names ../rigs/beam_saturating.yaml, which the bag does not carry" in proc.stderr
    assert not (tmp_path / "elsewhere.yaml").exists() and not (tmp_path / "up.yaml").exists()
    assert list(tmp_dir.iterdir()) == []


def test_a_restored_file_is_never_written_through_a_link_or_over_a_file(tmp_path):
    target = tmp_path / "target.txt"
    target.write_text("keep\n")
    (tmp_path / "link.yaml").symlink_to(target)
    with pytest.raises(OSError):
        write_new_file(tmp_path, "link.yaml", b"overwritten\n")
    with pytest.raises(FileExistsError):
        write_new_file(tmp_path, "target.txt", b"overwritten\n")
    assert target.read_text() == "keep\n"


def test_an_output_path_that_is_a_link_or_an_existing_file_is_refused(tmp_path):
    target = tmp_path / "precious.mcap"
    target.write_bytes(b"keep")
    link = tmp_path / "link.mcap"
    link.symlink_to(target)
    with pytest.raises(ConfigError, match="symbolic link"):
        checked_output_path(link, "--out", force=True)
    with pytest.raises(ConfigError, match="give --force"):
        checked_output_path(target, "--out", force=False)
    assert checked_output_path(target, "--out", force=True) == target
    linked_folder = tmp_path / "folder_link"
    linked_folder.symlink_to(tmp_path)
    assert checked_output_path(linked_folder / "new.mcap", "--out", force=False) == linked_folder / "new.mcap"
