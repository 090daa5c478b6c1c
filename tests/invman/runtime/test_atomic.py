from pathlib import Path

import pytest

from invman.runtime.atomic import write_bytes_via, write_json, write_text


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


def test_a_set_of_files_is_all_or_nothing(tmp_path, monkeypatch):
    import os

    from invman.runtime.atomic import write_texts

    first, second = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    write_texts({first: "old domain", second: "old problem"})
    real = os.fdopen
    calls = []

    def fail_on_the_second(*args, **kwargs):
        calls.append(args)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        return real(*args, **kwargs)

    monkeypatch.setattr(os, "fdopen", fail_on_the_second)
    with pytest.raises(OSError):
        write_texts({first: "new domain", second: "new problem"})
    assert (first.read_text(), second.read_text()) == ("old domain", "old problem")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["domain.pddl", "problem.pddl"]


def test_json_refuses_non_finite_numbers(tmp_path):
    from invman.errors import ConfigError

    with pytest.raises(ConfigError, match="non-finite"):
        write_json(tmp_path / "b.json", {"x": float("nan")})
    assert not (tmp_path / "b.json").exists()


def test_check_writable_names_the_bad_output(tmp_path):
    from invman.errors import ConfigError
    from invman.runtime.atomic import check_writable

    (tmp_path / "file").write_text("x")
    with pytest.raises(ConfigError, match="is a folder"):
        check_writable(tmp_path)
    with pytest.raises(ConfigError, match="is a file, not a folder"):
        check_writable(tmp_path / "file" / "out.json")
    assert check_writable(tmp_path / "new" / "out.json") == tmp_path / "new" / "out.json"
