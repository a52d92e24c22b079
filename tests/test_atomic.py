"""Atomic writes: all or nothing, and errors that name the file asked for, not the temporary."""

from __future__ import annotations

import subprocess
import sys

import pytest

from reliefkit._atomic import atomic_path, write_text


def test_a_missing_folder_names_the_target_not_the_temporary(tmp_path):
    target = tmp_path / "nowhere" / "x.glsl"
    with pytest.raises(FileNotFoundError) as raised:
        write_text(target, "void main() {}")
    message = raised.value.strerror
    assert message == f"cannot write {target}: folder '{target.parent}' does not exist"
    assert ".x.glsl." not in str(raised.value)


def test_a_writer_failing_on_the_temporary_is_reported_on_the_target(tmp_path):
    target = tmp_path / "out.bin"
    with pytest.raises(OSError) as raised, atomic_path(target) as tmp:
        raise PermissionError(13, "Permission denied", str(tmp))
    assert raised.value.strerror == f"cannot write {target}: Permission denied"
    assert str(tmp) not in str(raised.value)
    assert list(tmp_path.iterdir()) == []  # nothing left behind


def test_other_errors_pass_through_and_leave_nothing(tmp_path):
    with pytest.raises(ValueError, match="bad pixels"), atomic_path(tmp_path / "a.png"):
        raise ValueError("bad pixels")
    assert list(tmp_path.iterdir()) == []


def test_export_shader_to_a_missing_folder_is_one_clean_line(tmp_path):
    target = tmp_path / "nonexistent" / "x.glsl"
    done = subprocess.run([sys.executable, "-m", "reliefkit", "export-shader", "--method", "pom",
                           "-o", str(target)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr == (f"reliefkit: error: cannot write {target}: folder "
                           f"'{target.parent}' does not exist\n")
    assert list(tmp_path.iterdir()) == []
