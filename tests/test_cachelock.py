"""Numba's on-disk cache saved under a lock (swarmvec/cachelock.py)."""

import subprocess
import sys
import threading

import pytest
from numba.core import caching

from swarmvec import cachelock, jitflags  # noqa: F401  (jitflags installs the lock)

STAMP = (1.0, 100)  # a source file's (mtime, size), as Numba stamps an index


def _files(path):
    return caching.IndexDataCacheFile(str(path), "mod.f-1.py311", STAMP)


def _interleaved_saves(path, monkeypatch, save):
    """Two threads save signatures A and B of one function at once, each waiting after it
    has read the index until the other has read it too (or 1 s, if the other cannot)."""
    both_read = threading.Barrier(2)
    load = caching.IndexDataCacheFile._load_index

    def slow_load(self):
        overloads = load(self)
        if threading.current_thread().name.startswith("save-"):
            try:
                both_read.wait(1.0)
            except threading.BrokenBarrierError:  # the other waits for the lock
                pass
        return overloads

    monkeypatch.setattr(caching.IndexDataCacheFile, "_load_index", slow_load)
    threads = [
        threading.Thread(target=save, args=(_files(path), key, data), name=f"save-{key}")
        for key, data in (("A", b"code of A"), ("B", b"code of B"))
    ]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    monkeypatch.setattr(caching.IndexDataCacheFile, "_load_index", load)


def test_the_lock_is_installed_by_importing_any_module_with_cached_kernels():
    from pathlib import Path

    import swarmvec

    root = Path(swarmvec.__file__).parent
    cached = [p for p in root.glob("*.py") if "cache=True" in p.read_text()]
    assert len(cached) >= 10
    for p in cached:
        text = p.read_text()
        assert "from . import jitflags" in text or "from .jitflags import" in text, p.name
    code = (
        "import sys; from swarmvec import rng; from numba.core import caching; "
        "sys.exit(0 if getattr(caching.IndexDataCacheFile.save, 'swarmvec_locked', False) else 3)"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_numbas_own_save_loses_an_entry_when_two_saves_interleave(tmp_path, monkeypatch):
    # the failure the lock is for, shown on Numba's own save (what install() replaced)
    own = caching.IndexDataCacheFile.save.__wrapped__
    _interleaved_saves(tmp_path, monkeypatch, own)
    f = _files(tmp_path)
    assert [f.load("A"), f.load("B")].count(None) == 1


def test_interleaved_saves_keep_both_entries_each_with_its_own_code(tmp_path, monkeypatch):
    _interleaved_saves(tmp_path, monkeypatch, caching.IndexDataCacheFile.save)
    f = _files(tmp_path)
    assert f.load("A") == b"code of A"
    assert f.load("B") == b"code of B"
    assert sorted(p.name for p in tmp_path.glob("*.nbc")) == ["mod.f-1.py311.1.nbc", "mod.f-1.py311.2.nbc"]


def test_a_signature_saved_again_keeps_its_file_and_the_others(tmp_path):
    f = _files(tmp_path)
    f.save("A", b"A, first")
    f.save("B", b"B")
    f.save("A", b"A, again")
    assert (f.load("A"), f.load("B")) == (b"A, again", b"B")
    assert len(list(tmp_path.glob("*.nbc"))) == 2


def test_the_data_is_written_before_the_index_names_it(tmp_path, monkeypatch):
    order = []
    for name in ("_save_data", "_save_index"):
        orig = getattr(caching.IndexDataCacheFile, name)

        def rec(self, *a, _orig=orig, _name=name):
            order.append(_name)
            return _orig(self, *a)

        monkeypatch.setattr(caching.IndexDataCacheFile, name, rec)
    _files(tmp_path).save("A", b"A")
    assert order == ["_save_data", "_save_index"]


def test_a_cache_directory_without_room_for_the_lock_saves_as_numba_does(tmp_path, monkeypatch):
    def no_lock_file(*a, **k):
        raise PermissionError("read-only")

    monkeypatch.setattr(cachelock.os, "open", no_lock_file)
    f = _files(tmp_path)
    f.save("A", b"A")
    assert f.load("A") == b"A"


def test_a_holder_that_never_lets_go_is_waited_for_no_longer_than_wait_s(tmp_path, monkeypatch):
    import fcntl
    import os
    import time

    monkeypatch.setattr(cachelock, "WAIT_S", 0.2)
    fd = os.open(tmp_path / cachelock.LOCK_NAME, os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)  # held by this test, as by a process stopped mid-save
    try:
        t0 = time.monotonic()
        f = _files(tmp_path)
        f.save("A", b"A")
        assert 0.2 <= time.monotonic() - t0 < 5.0
        assert f.load("A") == b"A"
    finally:
        os.close(fd)


@pytest.mark.parametrize("twice", [False, True])
def test_install_wraps_numbas_save_once(twice):
    if twice:
        cachelock.install()
    save = caching.IndexDataCacheFile.save
    assert save.swarmvec_locked
    assert not getattr(save.__wrapped__, "swarmvec_locked", False)
