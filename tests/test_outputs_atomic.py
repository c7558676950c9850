"""Issue 30: every output is written atomically, and refused before any work when it is a FIFO,
a device or the same file as an input.

All out of process, as a user runs them.  The kill family starts each writer over an existing
good output (a sentinel, not the command's) and SIGKILLs it at several moments — the moment
its temporary file holds data (mid-write), and at random delays over the time of a complete
run — then finds the file byte-identical to the old one or equal to a complete new one (the
command's own output, from a run left to finish).  The refusal family crosses every writer
with a FIFO, /dev/full, /dev/null and the profile reached by a symlink and by a hard link.
"""

from __future__ import annotations

import io
import os
import random
import subprocess
import sys
import time
from pathlib import Path

import pytest

from vsatctl.ident import synthetic
from vsatctl.ident.io import write_log
from vsatctl.profile import builtin_profile_text

VSATCTL = [sys.executable, "-m", "vsatctl"]
#: no case may take this long (a FIFO output used to block until a reader came)
HANG_S = 60
#: a complete run, which may compile the kernel on a cold numba cache
COLD_S = 600
OLD = b"an older good output, which a kill must never leave torn\n"
#: random kill moments per writer, besides the mid-write one
RANDOM_KILLS = 2


def vsatctl(args, cwd, timeout=HANG_S, **kw):
    """Run vsatctl out of process (a cold numba cache compiles for up to minutes: the
    reference runs get :data:`COLD_S`)."""
    return subprocess.run(
        [*VSATCTL, *args], cwd=cwd, capture_output=True, text=True, timeout=timeout, **kw
    )


@pytest.fixture(scope="module")
def d(tmp_path_factory):
    root = tmp_path_factory.mktemp("outputs")
    write_log(root / "step.csv", synthetic.openloop_step_log(noise_bits=0.5, seed=1))
    (root / "p.toml").write_text(builtin_profile_text())
    (root / "sc.toml").write_text("[[run]]\nfrom = 1000\nto = 4000\n")
    os.mkfifo(root / "fifo")
    return root


# --- the kill family --------------------------------------------------------------------------

#: writer -> (arguments, {out} the output file, {outdir} its folder; the output's file name)
KILL_WRITERS = {
    "simulate-csv": (["simulate", "--duration", "120", "--csv", "{out}"], "run.csv"),
    "simulate-mat": (["simulate", "--duration", "120", "--mat", "{out}"], "run.mat"),
    "simulate-plot": (["simulate", "--duration", "120", "--plot", "{out}"], "run.png"),
    "kinematics-out": (
        ["kinematics", "table", "--step-deg", "0.01", "--out", "{out}"],
        "table.csv",
    ),
    "profile-export": (["profile", "export", "--force", "{out}"], "copy.toml"),
    "identify-write-profile": (
        ["identify", "openloop", "{d}/step.csv", "--write-profile", "{out}", "--force"],
        "identified.toml",
    ),
    "identify-plot": (["identify", "openloop", "{d}/step.csv", "--plot", "{out}"], "step.svg"),
    "montecarlo-mat": (["montecarlo", "--n", "20", "--json", "--mat", "{out}"], "mc.mat"),
    "tune-write-profile": (
        ["tune", "--budget", "2", "--n", "4", "--verify-n", "4", "--json",
         "--write-profile", "{out}", "--force"],
        "tuned.toml",
    ),  # fmt: skip
    "shaper-plot": (["shaper", "--plot", "{out}"], "shapers.png"),
    "firmware-generate": (["firmware", "generate", "--out", "{outdir}"], "vsat_config.h"),
    "firmware-build-hex": (["firmware", "build", "--json", "--out", "{outdir}"], "vsat.hex"),
}


def _argv(name, out: Path, d: Path):
    args, _ = KILL_WRITERS[name]
    return [a.format(out=out, outdir=out.parent, d=d) for a in args]


_REFERENCE: dict[str, tuple[bytes, float]] = {}


def reference(name, d, folder: Path) -> tuple[bytes, float]:
    """The complete new output of a run left to finish, and its wall time."""
    if name not in _REFERENCE:
        out = folder / "reference" / KILL_WRITERS[name][1]
        out.parent.mkdir(parents=True)
        t0 = time.monotonic()
        r = vsatctl(_argv(name, out, d), d, timeout=COLD_S)
        assert r.returncode == 0, r.stderr
        _REFERENCE[name] = (out.read_bytes(), time.monotonic() - t0)
    return _REFERENCE[name]


def _is_complete_new(data: bytes, ref: bytes, suffix: str) -> bool:
    if suffix == ".mat":  # its header holds the time it was written
        from scipy.io import loadmat

        try:
            got, want = loadmat(io.BytesIO(data)), loadmat(io.BytesIO(ref))
        except Exception:  # noqa: BLE001 - a torn file fails to load in many ways
            return False
        keys = {k for k in want if not k.startswith("__")}
        return keys == {k for k in got if not k.startswith("__")}
    if suffix == ".svg":  # its metadata holds the date
        return data.rstrip().endswith(b"</svg>") and len(data) > 0.9 * len(ref)
    return data == ref


def _temporaries(out: Path) -> list[Path]:
    return sorted(out.parent.glob(f".{out.name}.*.tmp*"))


def _kill_mid_write(p: subprocess.Popen, out: Path, old_stat) -> bool:
    """SIGKILL ``p`` once its temporary file holds data, or the output changed; True when the
    temporary file was seen."""
    deadline = time.monotonic() + HANG_S
    while p.poll() is None and time.monotonic() < deadline:
        tmps = [t for t in _temporaries(out) if t.exists() and t.stat().st_size > 0]
        st = out.stat()
        if tmps or (st.st_size, st.st_mtime_ns, st.st_ino) != old_stat:
            p.kill()
            return bool(tmps)
        time.sleep(0.0005)
    p.kill()
    return False


@pytest.mark.slow
@pytest.mark.parametrize("name", list(KILL_WRITERS))
def test_a_kill_at_any_moment_leaves_the_old_output_or_the_complete_new_one(
    name, d, tmp_path_factory
):
    folder = tmp_path_factory.mktemp(f"kill-{name}")
    ref, wall = reference(name, d, folder)
    rng = random.Random(name)
    moments = ["mid-write", *(rng.uniform(0.5, 1.05) * wall for _ in range(RANDOM_KILLS))]
    seen_tmp = False
    for i, moment in enumerate(moments):
        out = folder / f"try{i}" / KILL_WRITERS[name][1]
        data, saw = _run_and_kill([*VSATCTL, *_argv(name, out, d)], out, moment, d)
        seen_tmp |= saw
        assert data == OLD or _is_complete_new(data, ref, out.suffix), (
            f"{name}, kill {moment}: {out} is torn ({len(data)} bytes; old {len(OLD)}, "
            f"new {len(ref)})"
        )
        # a kill -9 may leave the temporary file (a dot-file beside the output), never more
        assert len(_temporaries(out)) <= 1
    assert seen_tmp or len(ref) < 100_000, f"{name}: never saw the temporary file"


def _run_and_kill(argv, out: Path, moment, cwd) -> tuple[bytes, bool]:
    """Start ``argv`` over an old ``out``, SIGKILL it at ``moment`` ("mid-write" or a delay in
    seconds); the output's bytes then, and whether its temporary file was seen."""
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(OLD)
    st = out.stat()
    saw = False
    p = subprocess.Popen(argv, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        if moment == "mid-write":
            saw = _kill_mid_write(p, out, (st.st_size, st.st_mtime_ns, st.st_ino))
        else:
            try:
                p.wait(timeout=moment)
            except subprocess.TimeoutExpired:
                p.kill()
    finally:
        p.kill()
        p.wait(timeout=HANG_S)
    return out.read_bytes(), saw


#: a writer that truncates its output and writes it in pieces, as vsatctl's did before
TORN_WRITER = """
import sys, time
with open(sys.argv[1], "w") as fh:
    for i in range(400):
        fh.write("%06d,%s\\n" % (i, "x" * 4000))
        fh.flush()
        time.sleep(0.002)
"""


def test_the_kill_check_catches_a_writer_that_is_not_atomic(tmp_path):
    """The check above, against a plain truncate-and-write writer, sees a torn file."""
    out = tmp_path / "torn.csv"
    data, saw = _run_and_kill([sys.executable, "-c", TORN_WRITER, str(out)], out, "mid-write",
                              tmp_path)  # fmt: skip
    assert not saw and data != OLD and len(data) < 400 * 4008  # neither old nor complete


def test_a_write_that_fails_part_way_leaves_the_old_output_and_no_temporary(d, tmp_path):
    """The disk fills up mid-write (RLIMIT_FSIZE: the 3 MB table's write fails at 100 kB with
    EFBIG, as on a full disk): one line, exit 2, the old file as it was, no temporary left."""
    import resource

    out = tmp_path / "table.csv"
    out.write_bytes(OLD)

    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000))

    r = vsatctl(["kinematics", "table", "--step-deg", "0.01", "--out", str(out)], d,
                preexec_fn=small_files)  # fmt: skip
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "File too large" in r.stderr and str(out) in r.stderr
    assert "Traceback" not in r.stderr and out.read_bytes() == OLD and not _temporaries(out)


# --- the refusal family -----------------------------------------------------------------------

#: writer -> (arguments before the output, the output's extension); every one takes --profile
WRITERS = {
    "simulate-csv": (["simulate", "--csv"], ".csv"),
    "simulate-mat": (["simulate", "--mat"], ".mat"),
    "simulate-plot": (["simulate", "--plot"], ".png"),
    "kinematics-out": (["kinematics", "table", "--out"], ".csv"),
    "profile-export": (["profile", "export", "--force"], ".toml"),
    "identify-write-profile": (
        ["identify", "openloop", "{d}/step.csv", "--force", "--write-profile"],
        ".toml",
    ),
    "identify-plot": (["identify", "openloop", "{d}/step.csv", "--plot"], ".png"),
    "identify-mat": (["identify", "openloop", "{d}/step.csv", "--mat"], ".mat"),
    "montecarlo-plot": (["montecarlo", "--n", "2", "--plot"], ".png"),
    "tune-write-profile": (["tune", "--budget", "2", "--force", "--write-profile"], ".toml"),
    "shaper-plot": (["shaper", "--plot"], ".png"),
    "filter-plot": (["filter", "lowpass", "--wc", "82", "--plot"], ".svg"),
    "point-plot": (["point", "--site", "10,10", "--sat", "0", "--plot"], ".png"),
    "serve-log": (["serve", "--port", "0", "--log"], ".jsonl"),
    "record-out": (["record", "--port", "/nonexistent-port", "--out"], ".csv"),
    "pil-csv": (["firmware", "pil", "--out", "{d}/fw-never", "--csv"], ".csv"),
}
#: kind -> (how the output is made from the folder and the extension, the message's fragment)
KINDS = {
    "fifo": (lambda d, ext: _fifo(d, ext), "is a FIFO"),
    "dev-full": (lambda d, ext: _device(d, ext, "/dev/full"), "is a device"),
    "dev-null": (lambda d, ext: _device(d, ext, "/dev/null"), "is a device"),
    "symlink-to-profile": (lambda d, ext: _link(d, ext, os.symlink), "same file as the input"),
    "hardlink-to-profile": (lambda d, ext: _link(d, ext, os.link), "same file as the input"),
}


#: outputs whose extension is checked first (a figure's format, .mat)
NAMED_BY_EXTENSION = (".png", ".svg", ".mat")


def _fifo(d: Path, ext: str) -> Path:
    p = d / f"fifo{ext}"
    if not p.exists():
        os.mkfifo(p)
    return p


def _device(d: Path, ext: str, dev: str) -> Path:
    """The device itself, or a symlink to it named with the extension the option asks for."""
    if ext not in NAMED_BY_EXTENSION:
        return Path(dev)
    p = d / f"{Path(dev).name}{ext}"
    if not p.is_symlink():
        os.symlink(dev, p)
    return p


def _link(d: Path, ext: str, how) -> Path:
    p = d / f"{how.__name__}-profile{ext}"
    if not p.exists():
        how(d / "p.toml", p)
    return p


REFUSALS = [(w, k) for w in WRITERS for k in KINDS]


def _refused(r, fragment: str):
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and len(lines) == 1, r.stderr
    assert fragment in r.stderr, r.stderr
    assert r.stdout == ""


@pytest.mark.parametrize("writer, kind", REFUSALS, ids=[f"{w}-{k}" for w, k in REFUSALS])
def test_an_output_that_is_a_fifo_a_device_or_an_input_is_refused_before_work(d, writer, kind):
    argv, ext = WRITERS[writer]
    make, fragment = KINDS[kind]
    out = make(d, ext)
    before = (d / "p.toml").read_bytes()
    t0 = time.monotonic()
    r = vsatctl([*(a.format(d=d) for a in argv), str(out), "--profile", str(d / "p.toml")], d)
    _refused(r, fragment)
    assert time.monotonic() - t0 < 20  # refused at once: no work, no blocking on the FIFO
    assert (d / "p.toml").read_bytes() == before


SAME_AS_INPUT = {
    "simulate-csv-onto-profile": (["simulate", "--profile", "{d}/p.toml", "--csv", "{d}/p.toml"],
                                  "--csv"),
    "simulate-csv-onto-scenario": (["simulate", "--scenario", "{d}/sc.toml", "--csv",
                                    "{d}/sc.toml"], "--scenario"),
    "simulate-csv-onto-profile-dotted": (["simulate", "--profile", "{d}/p.toml", "--csv",
                                          "{d}/./p.toml"], "--profile"),
    "openloop-write-profile-onto-its-log": (["identify", "openloop", "{d}/step.csv",
                                             "--write-profile", "{d}/step.csv", "--force"],
                                            "FILES"),
    "openloop-plot-onto-its-log": (["identify", "openloop", "{d}/step.csv", "--plot",
                                    "{link}.png"], "same file as the input"),
    "kinematics-out-onto-profile": (["kinematics", "table", "--profile", "{d}/p.toml",
                                     "--out", "{d}/p.toml"], "--profile"),
    "kinematics-group-profile": (["kinematics", "--profile", "{d}/p.toml", "table",
                                  "--out", "{d}/p.toml"], "--profile"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(SAME_AS_INPUT))
def test_an_output_onto_an_input_is_refused_and_the_input_kept(d, case):
    argv, fragment = SAME_AS_INPUT[case]
    link = d / "step-link"
    for ext in (".png",):
        if not (d / f"step-link{ext}").exists():
            os.symlink(d / "step.csv", d / f"step-link{ext}")
    inputs = {p: p.read_bytes() for p in (d / "p.toml", d / "sc.toml", d / "step.csv")}
    r = vsatctl([a.format(d=d, link=link) for a in argv], d)
    _refused(r, "same file as the input")
    assert fragment in r.stderr
    for p, data in inputs.items():
        assert p.read_bytes() == data, p


def test_tune_write_profile_onto_an_existing_file_needs_force(d, tmp_path):
    out = tmp_path / "tuned.toml"
    out.write_bytes(OLD)
    r = vsatctl(["tune", "--budget", "2", "--write-profile", str(out)], d, timeout=20)
    _refused(r, "exists; pass --force")
    assert out.read_bytes() == OLD


def test_two_outputs_naming_one_file_are_refused(d, tmp_path):
    f = tmp_path / "x.csv"
    r = vsatctl(["identify", "openloop", str(d / "step.csv"), "--plot", str(tmp_path / "x.png"),
                 "--write-profile", str(f), "--mat", str(tmp_path / "x.mat")], d)  # fmt: skip
    assert r.returncode == 0, r.stderr
    os.symlink(f, tmp_path / "y.mat")
    r = vsatctl(["identify", "openloop", str(d / "step.csv"), "--force",
                 "--write-profile", str(f), "--mat", str(tmp_path / "y.mat")], d)  # fmt: skip
    _refused(r, "is the same file as --write-profile")


def test_a_figure_written_through_a_symlink_keeps_the_link(d, tmp_path):
    real = tmp_path / "real.png"
    real.write_bytes(OLD)
    os.symlink(real, tmp_path / "link.png")
    r = vsatctl(["shaper", "--plot", str(tmp_path / "link.png")], d)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "link.png").is_symlink()
    assert real.read_bytes().startswith(b"\x89PNG") and not _temporaries(real)
