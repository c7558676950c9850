"""fileio's one atomic writer (issue 30): what a reader sees of the target at every step."""

from __future__ import annotations

import os
import stat

import pytest

from vsatctl.errors import ConfigError
from vsatctl.fileio import (
    atomic_output,
    atomic_path,
    check_writable_output,
    refuse_output_onto_inputs,
    write_bytes_atomic,
    write_text_atomic,
)


def test_the_target_holds_the_old_bytes_until_the_block_ends(tmp_path):
    out = tmp_path / "x.csv"
    out.write_text("old\n")
    with atomic_output(out, newline="") as fh:
        fh.write("new,")
        fh.flush()
        assert out.read_text() == "old\n"  # the reader never sees half a file
    assert out.read_text() == "new,"
    assert os.listdir(tmp_path) == ["x.csv"]


@pytest.mark.parametrize("exc", [RuntimeError, KeyboardInterrupt])
def test_an_error_or_an_interrupt_removes_the_temporary_file_and_keeps_the_target(tmp_path, exc):
    out = tmp_path / "x.png"
    out.write_bytes(b"old")
    with pytest.raises(exc):
        with atomic_path(out) as tmp:
            assert tmp.parent == tmp_path and tmp.name.endswith(".tmp.png")
            tmp.write_bytes(b"half")
            raise exc()
    assert out.read_bytes() == b"old" and os.listdir(tmp_path) == ["x.png"]


def test_an_os_error_names_the_users_file_not_the_temporary_one(tmp_path, monkeypatch):
    import errno

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr("vsatctl.fileio.os.fsync", full)
    with pytest.raises(OSError) as info:
        write_text_atomic(tmp_path / "late.toml", "x")
    assert info.value.filename == str(tmp_path / "late.toml")
    assert os.listdir(tmp_path) == []


def test_a_symlink_is_written_through_and_the_mode_kept(tmp_path):
    real = tmp_path / "real.bin"
    real.write_bytes(b"old")
    real.chmod(0o640)
    (tmp_path / "link.bin").symlink_to(real)
    write_bytes_atomic(tmp_path / "link.bin", b"new")
    assert (tmp_path / "link.bin").is_symlink() and real.read_bytes() == b"new"
    assert stat.S_IMODE(real.stat().st_mode) == 0o640


def test_a_new_file_gets_the_umask_mode_not_the_temporary_files_0600(tmp_path):
    old = os.umask(0o022)
    try:
        write_text_atomic(tmp_path / "new.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "new.txt").stat().st_mode) == 0o644


@pytest.mark.parametrize("path, fragment", [("/dev/null", "is a device"),
                                            ("/dev/full", "is a device")])  # fmt: skip
def test_devices_are_refused(path, fragment):
    with pytest.raises(ConfigError, match=fragment):
        check_writable_output(path, "--csv")


def test_a_fifo_is_refused_without_blocking(tmp_path):
    os.mkfifo(tmp_path / "f")
    with pytest.raises(ConfigError, match="is a FIFO"):
        check_writable_output(tmp_path / "f", "--csv")


def test_same_file_is_found_through_symlinks_hard_links_and_dots(tmp_path):
    p = tmp_path / "p.toml"
    p.write_text("x")
    os.link(p, tmp_path / "hard")
    (tmp_path / "soft").symlink_to(p)
    for out in (p, tmp_path / "hard", tmp_path / "soft", tmp_path / "." / "p.toml"):
        with pytest.raises(ConfigError, match="same file as the input --profile"):
            refuse_output_onto_inputs({"--csv": out}, {"--profile": p})
    refuse_output_onto_inputs({"--csv": tmp_path / "other.csv"}, {"--profile": p})
    with pytest.raises(ConfigError, match="same file as --csv"):
        refuse_output_onto_inputs({"--csv": tmp_path / "o", "--plot": tmp_path / "./o"}, {})
