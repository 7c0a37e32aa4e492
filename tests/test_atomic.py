"""Writes replace a file whole or not at all."""
import pytest

from engine.atomic import replacing


def test_success_replaces_the_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "dance.bvh"
    target.write_text("old")
    with replacing(target) as tmp:
        assert tmp.parent == tmp_path and tmp != target
        tmp.write_text("new")
        assert target.read_text() == "old"  # nothing visible until the block ends
    assert target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dance.bvh"]


def test_failure_keeps_the_old_file_and_removes_the_temporary(tmp_path):
    target = tmp_path / "song.npz"
    target.write_text("saved before")
    with pytest.raises(RuntimeError):
        with replacing(target, suffix=".npz") as tmp:
            assert tmp.suffix == ".npz"
            tmp.write_text("half writ")
            raise RuntimeError("disk full")
    assert target.read_text() == "saved before"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["song.npz"]
