"""The results folder: staged beside ``--out``, swapped in whole, one run at a time (camchar.io.staging)."""

from __future__ import annotations

import errno
import json
import os
import signal
import stat
import subprocess
import sys
import time

import pytest

from camchar.errors import InputError, OutputExistsError
from camchar.io import staging
from camchar.io.staging import RUN_MARKER, OutputLocked, exchange, output_lock, staged_output


def _names(folder):
    return sorted(p.name for p in folder.iterdir())


def _run(out, files, force=False, **kw):
    with staged_output(out, force, **kw) as stage:
        for name, text in files.items():
            (stage / name).write_text(text)
    return out


def test_a_new_folder_gets_the_files_and_a_marker_listing_them(tmp_path):
    out = _run(tmp_path / "a" / "cal", {"x.txt": "1", "y.txt": "2"})  # missing parents made
    assert _names(out) == [RUN_MARKER, "x.txt", "y.txt"]
    marker = json.loads((out / RUN_MARKER).read_text())
    assert marker["schema"] == "camchar.run/1" and marker["files"] == ["x.txt", "y.txt"]
    assert _names(out.parent) == ["cal"]  # no staging folder, no lock file left


def test_force_replaces_the_whole_folder_and_only_then(tmp_path):
    out = _run(tmp_path / "cal", {"old1.txt": "old", "old2.txt": "old"})
    with pytest.raises(OutputExistsError, match="--force"):
        _run(out, {"new.txt": "new"})
    assert _names(out) == [RUN_MARKER, "old1.txt", "old2.txt"]
    _run(out, {"new.txt": "new"}, force=True)
    assert _names(out) == [RUN_MARKER, "new.txt"]  # nothing of the old set survives
    assert _names(tmp_path) == ["cal"]


def test_a_failing_run_leaves_the_old_results_untouched(tmp_path):
    out = _run(tmp_path / "cal", {"old.txt": "old"})
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(RuntimeError, match="boom"):
        with staged_output(out, force=True) as stage:
            (stage / "new.txt").write_text("half")
            assert (stage.parent == out.parent) and stage.name.startswith(".cal.staging-")
            assert (tmp_path / ".cal.lock").exists()
            raise RuntimeError("boom")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert _names(tmp_path) == ["cal"]
    with pytest.raises(KeyboardInterrupt):  # an interrupt too
        with staged_output(tmp_path / "fresh") as stage:
            (stage / "a").write_text("a")
            raise KeyboardInterrupt
    assert _names(tmp_path) == ["cal"]


def test_a_folder_with_files_camchar_did_not_write_is_never_replaced(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("mine")
    for force in (False, True):
        with pytest.raises(InputError, match=r"did not write \(thesis.tex\)"):
            _run(mine, {"a": "a"}, force=force)
    assert _names(mine) == ["thesis.tex"]
    # a file added to a results folder after the run makes it the user's too
    out = _run(tmp_path / "cal", {"a": "a"})
    (out / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="notes.txt"):
        _run(out, {"b": "b"}, force=True)
    assert _names(out) == [RUN_MARKER, "a", "notes.txt"]
    # legacy: a folder camchar wrote before markers (named by one of its files) is replaced
    old = tmp_path / "old"
    old.mkdir()
    (old / "calibration.json").write_text("{}")
    (old / "heikkila.opencv.yaml").write_text("%YAML:1.0")
    with pytest.raises(InputError):
        _run(old, {"b": "b"}, force=True)
    _run(old, {"b": "b"}, force=True, legacy=("calibration.json",))
    assert _names(old) == [RUN_MARKER, "b"]
    # an empty folder is taken as it is; a file is refused
    empty = tmp_path / "empty"
    empty.mkdir()
    assert _names(_run(empty, {"c": "c"})) == [RUN_MARKER, "c"]
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="not a folder"):
        _run(tmp_path / "file", {"c": "c"}, force=True)


def test_the_staging_folder_honours_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        with staged_output(tmp_path / "cal") as stage:
            assert stat.S_IMODE(stage.stat().st_mode) == 0o750
        assert stat.S_IMODE((tmp_path / "cal").stat().st_mode) == 0o750
    finally:
        os.umask(old)


def test_a_second_run_into_the_same_folder_is_refused(tmp_path):
    out = tmp_path / "cal"
    with staged_output(out) as stage:
        (stage / "a").write_text("first")
        with pytest.raises(OutputLocked, match="another camchar run is writing"):
            _run(out, {"b": "second"}, force=True)
        _run(tmp_path / "other", {"b": "b"})  # another folder beside it is free
    assert _names(out) == [RUN_MARKER, "a"]
    assert _names(tmp_path) == ["cal", "other"]


_HOLDER = """
import sys, time
from camchar.io.staging import staged_output
with staged_output(sys.argv[1]) as stage:
    (stage / "half").write_text("x")
    print("holding", flush=True)
    time.sleep(60)
"""


def test_a_killed_run_releases_the_lock_and_its_staging_folder_goes_with_the_next_run(tmp_path):
    out = tmp_path / "cal"
    p = subprocess.Popen([sys.executable, "-c", _HOLDER, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "holding"
        with pytest.raises(OutputLocked):
            _run(out, {"a": "a"})
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait(10)
    left = _names(tmp_path)
    assert left[0] == ".cal.lock" and left[1].startswith(".cal.staging-") and len(left) == 2
    _run(out, {"a": "a"})  # the kernel released the lock; the staging folder is removed
    assert _names(tmp_path) == ["cal"] and _names(out) == [RUN_MARKER, "a"]


def test_two_renames_where_the_folders_cannot_be_exchanged(tmp_path, monkeypatch):
    out = _run(tmp_path / "cal", {"old.txt": "old"})

    def unsupported(a, b):
        raise OSError(errno.EINVAL, "not on this file system")

    monkeypatch.setattr(staging, "exchange", unsupported)
    _run(out, {"new.txt": "new"}, force=True)
    assert _names(out) == [RUN_MARKER, "new.txt"] and _names(tmp_path) == ["cal"]
    # a run killed between the two renames: the old set waits beside it, and goes back
    os.rename(out, tmp_path / ".cal.old-abc123")
    with pytest.raises(OutputExistsError):
        _run(out, {"x": "x"})
    assert _names(out) == [RUN_MARKER, "new.txt"] and _names(tmp_path) == ["cal"]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="renameat2 is Linux's")
def test_exchange_swaps_two_folders(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "in_a").write_text("a")
    (b / "in_b").write_text("b")
    exchange(a, b)
    assert _names(a) == ["in_b"] and _names(b) == ["in_a"]
    with pytest.raises(OSError) as e:
        exchange(a, tmp_path / "missing")
    assert e.value.errno == errno.ENOENT


def test_the_lock_file_is_removed_and_taken_again(tmp_path):
    out = tmp_path / "cal"
    for _ in range(2):
        t0 = time.perf_counter()
        with output_lock(out) as path:
            assert path == tmp_path / ".cal.lock" and path.exists()
        assert not path.exists() and time.perf_counter() - t0 < 1
