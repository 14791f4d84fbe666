"""The kernel cache (amb_core.compiled): one directory per version of the sources, the stale
ones of a checkout removed, a user cache left alone."""
from __future__ import annotations

from amb_core import compiled


def test_stale_kernel_caches_of_the_package_are_removed_and_the_current_one_kept():
    cache_root = compiled.PACKAGE / "__pycache__"
    current = compiled.kernel_cache_dir()
    assert current.parent == cache_root, "the checkout's package is writable: its cache lives in it"
    stale = cache_root / "numba-0000000000000000"
    stale.mkdir(parents=True, exist_ok=True)
    (stale / "kernel.nbi").write_bytes(b"old")
    current.mkdir(parents=True, exist_ok=True)
    compiled.remove_stale_caches(current)
    assert not stale.exists() and current.is_dir()


def test_a_cache_outside_the_package_prunes_nothing(tmp_path):
    other = tmp_path / "numba-1111111111111111"
    current = tmp_path / "numba-2222222222222222"
    other.mkdir()
    current.mkdir()
    compiled.remove_stale_caches(current)
    assert other.is_dir() and current.is_dir()


def test_the_cache_directory_changes_with_the_sources(tmp_path, monkeypatch):
    """Any change to a source of amb_core names a new directory (numba alone would keep using
    a kernel whose inlined jitable functions in another file changed)."""
    before = compiled.kernel_cache_dir().name
    monkeypatch.setattr(compiled, "PACKAGE", tmp_path)
    (tmp_path / "a.py").write_text("x = 1\n")
    first = compiled.kernel_cache_dir().name
    (tmp_path / "a.py").write_text("x = 2\n")
    assert compiled.kernel_cache_dir().name != first
    assert before.startswith("numba-") and first.startswith("numba-")


def test_warm_kernels_runs_once_per_cache_and_reports_a_bad_scenario_in_one_line(tmp_path, monkeypatch, capsys):
    """`./amb-hil` calls it on every command: with --if-cold it compiles only into a cache
    directory that has no marker yet; a scenario it cannot read is one error line, status 2."""
    from amb_core.beam import warm_kernels
    warmed = []
    monkeypatch.setattr(warm_kernels, "active_cache_dir", lambda: tmp_path / "numba-x")
    monkeypatch.setattr(warm_kernels, "warm", lambda paths: warmed.append(list(paths)))
    assert warm_kernels.main(["--if-cold", "a.yaml"]) == 0
    assert warm_kernels.main(["--if-cold", "a.yaml"]) == 0
    assert warmed == [["a.yaml"]] and (tmp_path / "numba-x" / warm_kernels.MARKER).exists()
    monkeypatch.undo()
    monkeypatch.setattr(warm_kernels, "active_cache_dir", lambda: tmp_path / "numba-y")
    assert warm_kernels.main([str(tmp_path / "missing.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("amb-hil: error: ") and "missing.yaml" in err[-1]
    assert not (tmp_path / "numba-y" / warm_kernels.MARKER).exists()
