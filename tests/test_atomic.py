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


def test_missing_folder_is_a_clear_refusal_naming_the_file(tmp_path):
    from engine.errors import CannotWrite, InputError

    target = tmp_path / "no" / "such" / "dance.bvh"
    with pytest.raises(CannotWrite) as err:
        with replacing(target) as tmp:
            tmp.write_text("never")
    assert isinstance(err.value, InputError) and isinstance(err.value, OSError)
    assert str(target) in str(err.value) and "folder does not exist" in str(err.value)


def test_a_folder_in_the_way_is_refused_and_left_alone(tmp_path):
    from engine.errors import CannotWrite

    (tmp_path / "dance.bvh").mkdir()
    with pytest.raises(CannotWrite, match="it is a folder"):
        with replacing(tmp_path / "dance.bvh") as tmp:
            tmp.write_text("never")
    assert (tmp_path / "dance.bvh").is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dance.bvh"]


def test_disk_full_keeps_the_old_file_and_names_it(tmp_path):
    import errno

    from engine.errors import CannotWrite

    target = tmp_path / "dance.bvh"
    target.write_text("saved before")
    with pytest.raises(CannotWrite, match="No space left"):
        with replacing(target) as tmp:
            tmp.write_text("half")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert target.read_text() == "saved before"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dance.bvh"]


def test_a_replaced_file_keeps_its_permissions_and_a_new_one_is_ordinary(tmp_path):
    import os
    import stat

    private = tmp_path / "mine.furitsuke"
    private.write_text("old")
    os.chmod(private, 0o600)
    with replacing(private) as tmp:
        tmp.write_text("new")
    assert private.read_text() == "new" and stat.S_IMODE(private.stat().st_mode) == 0o600
    fresh = tmp_path / "new.furitsuke"
    with replacing(fresh) as tmp:
        tmp.write_text("x")
    assert stat.S_IMODE(fresh.stat().st_mode) == 0o644
