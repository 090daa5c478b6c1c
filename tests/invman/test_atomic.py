from pathlib import Path

import pytest

from invman.atomic import write_bytes_via, write_json, write_text


def test_atomic_write_replaces_whole_and_keeps_normal_permissions(tmp_path):
    target = write_text(tmp_path / "a" / "out.txt", "one")
    write_json(target, {"two": 2})
    assert target.read_text() == '{\n  "two": 2\n}\n'
    assert target.stat().st_mode & 0o044  # readable by others under the usual umask
    assert [p.name for p in target.parent.iterdir()] == ["out.txt"]


def test_failed_write_leaves_the_old_file(tmp_path):
    target = write_text(tmp_path / "out.zip", "old")

    def half_then_crash(tmp: str) -> None:
        Path(tmp).write_text("half a fi")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_bytes_via(target, half_then_crash)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.zip"]
