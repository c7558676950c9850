"""Issue 30: how a command ends when its process is treated roughly, out of process as a user
does it — a reader of stdout that goes away (``| head -1``), a closed stdout (``>&-``),
SIGINT/SIGTERM/SIGHUP part way through the work, an ASCII-only terminal (``LANG=C``,
``PYTHONIOENCODING=ascii``) with a profile or a path in other letters, a bogus ``MPLBACKEND``.
Every case ends with one line at most on stderr and never a traceback.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from vsatctl.profile import builtin_profile_text

VSATCTL = [sys.executable, "-m", "vsatctl"]
TIMEOUT_S = 60
OLD = b"an older good output\n"


def _clean(err: str) -> None:
    assert "Traceback" not in err and "Exception ignored" not in err, err
    assert len(err.strip().splitlines()) <= 1, err


@pytest.fixture(scope="module")
def d(tmp_path_factory):
    root = tmp_path_factory.mktemp("edges")
    accented = "Antenne \u00e9t\u00e9 \u00b5"
    text = builtin_profile_text().replace('name = "SF1200"', f'name = "{accented}"')
    (root / "accent.toml").write_text(text, encoding="utf-8")
    return root


# --- a reader that goes away ------------------------------------------------------------------

PIPED = {
    "kinematics-table": ["kinematics", "table"],
    "kinematics-table-json": ["kinematics", "table", "--json"],
    "kinematics-table-csv-stdout": ["kinematics", "table", "--csv", "-"],
    "profile-show": ["profile", "show"],
    "profile-show-json": ["profile", "show", "--json"],
    "analyze-thesis-tables": ["analyze", "--thesis-tables"],
}


@pytest.mark.parametrize("when", ["after-one-line", "at-once"])
@pytest.mark.parametrize("name", list(PIPED))
def test_a_closed_pipe_on_stdout_ends_quietly_with_exit_0(name, when, d):
    p = subprocess.Popen(
        [*VSATCTL, *PIPED[name]], cwd=d, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    if when == "after-one-line":
        assert p.stdout.readline()  # as head -1 does
    p.stdout.close()
    err = p.stderr.read().decode()
    p.wait(timeout=TIMEOUT_S)
    assert p.returncode == 0, err
    assert err == "", err


def test_head_in_a_shell_pipeline_exits_0(d):
    r = subprocess.run(
        ["bash", "-c", "set -o pipefail; " + " ".join(VSATCTL) + " kinematics table | head -1"],
        cwd=d, capture_output=True, text=True, timeout=TIMEOUT_S,
    )  # fmt: skip
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert len(r.stdout.splitlines()) == 1


@pytest.mark.parametrize(
    "args",
    [["kinematics", "table"], ["profile", "show", "--json"], ["--version"], ["--help"]],
    ids=["table", "json", "version", "help"],
)
def test_a_closed_stdout_is_one_line_and_exit_2(args, d):
    cmd = " ".join([*VSATCTL, *args]) + " >&-"
    r = subprocess.run(["bash", "-c", cmd], cwd=d, capture_output=True, text=True,
                       timeout=TIMEOUT_S)  # fmt: skip
    assert r.returncode == 2, r.stderr
    _clean(r.stderr)
    assert "stdout is closed" in r.stderr


# --- signals ----------------------------------------------------------------------------------

#: long commands (each runs for tens of seconds), the output each holds open, its name
LONG = {
    "simulate": (["simulate", "--duration", "3000", "--json", "--csv", "{out}"], "run.csv"),
    "montecarlo": (["montecarlo", "--n", "200000", "--json", "--mat", "{out}"], "mc.mat"),
    "tune": (["tune", "--budget", "400", "--json", "--force", "--write-profile", "{out}"],
             "tuned.toml"),
    "firmware-sil": (["firmware", "sil", "--n", "2000000", "--json"], None),
    "report": (["report", "--json", "--out", "{dir}"], "index.html"),
}  # fmt: skip
SIGNALS = {"SIGINT": signal.SIGINT, "SIGTERM": signal.SIGTERM, "SIGHUP": signal.SIGHUP}
#: how long a command has worked when the signal comes (after its imports)
WORK_S = 3.0


@pytest.mark.slow
@pytest.mark.parametrize("signame", list(SIGNALS))
@pytest.mark.parametrize("name", list(LONG))
def test_a_signal_ends_the_command_with_one_line_and_128_plus_its_number(name, signame, tmp_path):
    args, fname = LONG[name]
    out = tmp_path / "o" / (fname or "none")
    out.parent.mkdir()
    out.write_bytes(OLD)
    argv = [a.format(out=out, dir=out.parent) for a in args]
    p = subprocess.Popen([*VSATCTL, *argv], cwd=tmp_path, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        time.sleep(WORK_S)
        assert p.poll() is None, p.communicate()
        p.send_signal(SIGNALS[signame])
        _, err = p.communicate(timeout=TIMEOUT_S)
    finally:
        p.kill()
    assert p.returncode == 128 + SIGNALS[signame], err
    _clean(err)
    assert f"vsatctl: interrupted ({signame})" in err
    assert out.read_bytes() == OLD  # the output is left as it was, never torn
    assert not list(out.parent.glob(".*.tmp*"))  # and no temporary file left behind


def test_a_signal_the_parent_ignored_stays_ignored(tmp_path):
    """nohup: SIGHUP ignored by the parent is not turned into an interrupt."""
    p = subprocess.Popen(
        ["bash", "-c", "trap '' HUP; exec " + " ".join(VSATCTL) + " kinematics table --json"],
        cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    time.sleep(0.3)
    p.send_signal(signal.SIGHUP)
    _, err = p.communicate(timeout=TIMEOUT_S)
    assert p.returncode == 0 and err == "", err


# --- encodings and environment -----------------------------------------------------------------

ASCII_ENV = {"LANG": "C", "LC_ALL": "C", "PYTHONIOENCODING": "ascii"}
ENCODED = {
    "profile-show": (["profile", "show", "--profile", "{d}/accent.toml"], 0),
    "profile-show-json": (["profile", "show", "--json", "--profile", "{d}/accent.toml"], 0),
    "kinematics-table": (["kinematics", "table", "--profile", "{d}/accent.toml"], 0),
    "simulate": (["simulate", "--profile", "{d}/accent.toml"], 0),
    "missing-accented-profile": (["simulate", "--profile", "{d}/\u00e9t\u00e9.toml"], 2),
    "accented-output": (["simulate", "--csv", "{d}/\u00e9t\u00e9.csv"], 0),
}


@pytest.mark.parametrize("env", ["ascii", "C-utf8-off"])
@pytest.mark.parametrize("name", list(ENCODED))
def test_an_ascii_terminal_never_gives_a_traceback(name, env, d):
    args, code = ENCODED[name]
    extra = ASCII_ENV if env == "ascii" else {"LANG": "C", "LC_ALL": "C", "PYTHONUTF8": "0",
                                              "PYTHONCOERCECLOCALE": "0"}  # fmt: skip
    r = subprocess.run(
        [*VSATCTL, *(a.format(d=d) for a in args)], cwd=d, capture_output=True,
        env={**os.environ, **extra}, timeout=TIMEOUT_S,
    )  # fmt: skip
    err = r.stderr.decode("ascii", "replace")
    assert r.returncode == code, err
    assert "Traceback" not in err
    if code == 2:
        assert len(err.strip().splitlines()) == 1
    if name.startswith("profile-show") and env == "ascii":
        assert b"\\xe9" in r.stdout or b"\\u00e9" in r.stdout  # escaped, not lost
    if name == "accented-output":
        assert Path(d, "\u00e9t\u00e9.csv").stat().st_size > 1000


@pytest.mark.parametrize("backend", ["bogus", "TkAgg", ""])
def test_a_bogus_mplbackend_still_draws_the_figure(backend, tmp_path):
    out = tmp_path / "shapers.png"
    r = subprocess.run(
        [*VSATCTL, "shaper", "--plot", str(out)], cwd=tmp_path, capture_output=True, text=True,
        env={**os.environ, "MPLBACKEND": backend}, timeout=TIMEOUT_S,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and r.stderr == ""
    assert out.read_bytes().startswith(b"\x89PNG")
