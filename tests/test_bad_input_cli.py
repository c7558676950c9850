"""The hostile-user suite of issue 18: every bad input is one line on stderr and exit 2.

Each case is a command line and the fragment its one-line message must hold.  Files are
generated small in a temporary folder; ``{d}`` in an argument is that folder.  Every case
runs in-process (``vsatctl.cli.main.main``), under a 30-s alarm, and asserts exit 2, no
traceback, nothing on stdout, and one line naming the problem.  The last test checks that the
whole suite stayed below 1 GiB of resident memory.
"""

from __future__ import annotations

import math
import os
import resource
import signal
import tomllib

import pytest

from vsatctl.cli.main import main
from vsatctl.ident import synthetic
from vsatctl.ident.io import write_log
from vsatctl.ident.profile_write import dump_toml
from vsatctl.profile import Profile, builtin_profile_text

HANG_S = 30
MAX_RSS_BYTES = 1 << 30

# --- files ----------------------------------------------------------------------------------

STEP_HEAD = "time_s,position_bits,u_bits,accel"


def _rows(n=40, dt=0.01, *, t=None, v=None):
    out = []
    for i in range(n):
        ti = f"{i * dt:.3f}" if t is None else t(i)
        rest = f"{2600 + 3 * i * i},150,{math.sin(i):.4f}" if v is None else v(i)
        out.append(f"{ti},{rest}")
    return out


def _csv(lines, end="\n"):
    return "\n".join([STEP_HEAD, *lines]) + end


def _bad_csvs() -> dict[str, tuple[str | bytes, str]]:
    """name -> (content, fragment of the message every identify command gives)."""
    good = _rows()
    huge_line = ",".join(["0.205", "9" * 600_000, "150", "9" * 600_000])
    big_cell = ",".join(["0.205", "9" * 150_000, "150", "1" + "0" * 150_000])
    return {
        "huge_line.csv": (_csv([*good[:20], huge_line, *good[21:]]), "longer than 1024 KiB"),
        "big_cell.csv": (_csv([*good[:20], big_cell, *good[21:]]), "field larger than field"),
        "no_newline.csv": (STEP_HEAD, "0 data rows"),
        "header_only.csv": (STEP_HEAD + "\n", "0 data rows"),
        "one_long_line.csv": ("x" * 1_100_000, "without a line break"),
        "empty.csv": ("", "empty file"),
        "comments_only.csv": ("# a\n# b\n\n", "empty file"),
        "t1e300.csv": (_csv(_rows(t=lambda i: f"{i + 1}e300")), "is beyond 1e+10 s"),
        "t_neg1e300.csv": (_csv(_rows(t=lambda i: f"-{40 - i}e300")), "is beyond 1e+10 s"),
        "v1e308.csv": (_csv(_rows(v=lambda i: f"{(-1) ** i}e308,150,-1e308")), "beyond +-1e+12"),
        "v1e13.csv": (_csv(_rows(v=lambda i: "1e13,150,1e13")), "is beyond +-1e+12"),
        "nan.csv": (_csv([*good[:5], "0.05,nan,150,nan", *good[6:]]), "is not a finite number"),
        "inf.csv": (_csv([*good[:5], "0.05,inf,150,inf", *good[6:]]), "is not a finite number"),
        "minus_inf.csv": (_csv([*good[:5], "0.05,-inf,150,-inf", *good[6:]]), "not a finite"),
        "empty_cell.csv": (_csv([*good[:5], "0.05,,150,", *good[6:]]), "an empty cell"),
        "abc.csv": (_csv([*good[:5], "0.05,abc,150,abc", *good[6:]]), "'abc' is not a number"),
        "time_abc.csv": (_csv([*good[:5], "zz,2600,150,0", *good[6:]]), "column 'time_s'"),
        "ragged_short.csv": (_csv([*good[:5], "0.05,2600", *good[6:]]), "line 7 has 2 fields"),
        "ragged_long.csv": (_csv([*good[:5], "0.05,1,2,3,4,5", *good[6:]]), "has 6 fields"),
        "backwards.csv": (_csv([*good[:5], "0.01,2600,150,0", *good[6:]]), "does not increase"),
        "dup_time.csv": (_csv([*good[:5], "0.04,2600,150,0", *good[6:]]), "does not increase"),
        "few.csv": (_csv(good[:5]), "5 data rows"),
        "binary.csv": (bytes(range(128, 256)) * 8, "not UTF-8 text"),
        "latin1.csv": (_csv(good).encode() + "0.5,caf\xe9,1,caf\xe9\n".encode("latin-1"), "UTF-8"),
        "dup_column.csv": (
            "time_s,position_bits,position_bits,u_bits,accel,accel\n"
            + "\n".join(f"{i * 0.01:.2f},1,1,150,1,1" for i in range(40))
            + "\n",
            "appears twice",
        ),
        "no_time.csv": (_csv(good).replace("time_s", "t", 1), "choose it with --time-col"),
        "quote.csv": (_csv([*good[:5], '0.05,"26', *good[6:]]), "line"),
    }


def _ms_step() -> str:
    log = synthetic.openloop_step_log(noise_bits=0.5, seed=3)
    lines = ["t_ms,position_bits,u_bits"]
    lines += [
        f"{t * 1000:.3f},{y:g},{u:g}"
        for t, y, u in zip(log.time_s, log["position_bits"], log["u_bits"], strict=True)
    ]
    return "\n".join(lines) + "\n"


def _profile_with(section: str, key: str, value) -> str:
    data = tomllib.loads(builtin_profile_text())
    data.setdefault(section, {})[key] = value
    return dump_toml(data)


def _scalar_fields() -> list[tuple[str, str, type]]:
    """(section, field, int|float) of every numeric profile field."""
    out = []
    for section, f in Profile.model_fields.items():
        model = f.annotation
        for name, g in model.model_fields.items():
            if g.annotation in (int, float):
                out.append((section, name, g.annotation))
    return out


@pytest.fixture(scope="module")
def d(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad")
    for name, (content, _) in _bad_csvs().items():
        p = root / name
        (p.write_bytes if isinstance(content, bytes) else p.write_text)(content)
    write_log(root / "step.csv", synthetic.openloop_step_log(noise_bits=0.5, seed=1))
    vib = synthetic.free_vibration_log(wd_rad_s=16.0, zeta=0.0133)
    write_log(root / "mode.csv", vib)
    write_log(root / "tones.csv", synthetic.multitone_log())
    (root / "const.csv").write_text(
        "time_s,accel\n" + "\n".join(f"{i * 0.01:.2f},1.0" for i in range(200)) + "\n"
    )
    (root / "ms_step.csv").write_text(_ms_step())
    (root / "existing.txt").write_text("a file\n")
    for ext in ("", ".png", ".csv", ".toml", ".jsonl"):
        (root / f"folder{ext}").mkdir()
    os.mkfifo(root / "fifo")
    (root / "big.toml").write_text("# padding\n" * 120_000)
    (root / "garbage.toml").write_bytes(bytes(range(256)) * 4)
    (root / "invalid.toml").write_text("[meta\nname = 1\n")
    (root / "bool.toml").write_text(_profile_with("controller", "period_s", True))
    (root / "tiny_period.toml").write_text(_profile_with("controller", "period_s", 1e-12))
    for i, (section, key, _) in enumerate(_scalar_fields()):
        (root / f"bool_{i}.toml").write_text(_profile_with(section, key, True))
        (root / f"str_{i}.toml").write_text(_profile_with(section, key, "1"))
    for name, value in PERIODS.items():
        (root / f"period_{name}.toml").write_text(_profile_with("controller", "period_s", value))
    (root / "section_int.toml").write_text(
        builtin_profile_text().replace("[controller]", "[controllerx]")
    )
    for name, text in SCENARIOS.items():
        (root / f"sc_{name}.toml").write_text(text)
    return root


# --- cases ----------------------------------------------------------------------------------

IDENTIFY = {
    "openloop": ["identify", "openloop"],
    "mode": ["identify", "mode", "--column", "accel"],
    "spectrum": ["identify", "spectrum", "--column", "accel"],
    "deadzone": ["identify", "deadzone", "--kp", "1", "--target", "3000"],
}

PERIODS = {"1e-12": 1e-12, "zero": 0.0, "negative": -0.01, "two": 2.0, "5e-5": 5e-5}

SCENARIOS = {
    "run_int": "run = 5\n",
    "run_str": 'run = "x"\n',
    "run_list_int": "run = [1, 2]\n",
    "defaults_str": 'defaults = "x"\n[[run]]\nfrom = 1000\nto = 4000\n',
    "defaults_list": "defaults = [1]\n[[run]]\nfrom = 1000\nto = 4000\n",
    "unknown": "bogus = 1\n[[run]]\nfrom = 1000\n",
    "no_runs": 'title = "x"\n',
    "invalid": "[[run]\n",
    "from_bool": "[[run]]\nfrom = true\nto = 4000\n",
    "to_str": '[[run]]\nfrom = 1000\nto = "far"\n',
    "to_out": "[[run]]\nfrom = 1000\nto = 1e9\n",
}
SCENARIO_MSG = {
    "run_int": "run must be [[run]] tables",
    "run_str": "run must be [[run]] tables",
    "run_list_int": "run must be [[run]] tables",
    "defaults_str": "defaults must be a table",
    "defaults_list": "defaults must be a table",
    "unknown": "unknown key(s) bogus",
    "no_runs": "no [[run]] tables",
    "invalid": "invalid TOML",
    "from_bool": "run 1",
    "to_str": "run 1",
    "to_out": "target_bits must be within",
}

#: commands that read --profile (arguments that otherwise succeed quickly)
PROFILE_USERS = {
    "profile-show": ["profile", "show"],
    "kinematics": ["kinematics", "table"],
    "point": ["point", "--site", "10,10", "--sat", "0"],
    "simulate": ["simulate"],
    "analyze": ["analyze", "pi"],
    "filter": ["filter", "lowpass", "--wc", "82"],
    "identify": ["identify", "spectrum", "{d}/tones.csv", "--column", "signal"],
    "montecarlo": ["montecarlo", "--n", "2"],
    "report": ["report", "--out", "{d}/report_out"],
    "serve": ["serve", "--port", "0"],
    "export": ["profile", "export", "{d}/exported_never.toml"],
}
PROFILE_KINDS = {
    "dev-zero": ("/dev/zero", "not a regular file"),
    "dev-urandom": ("/dev/urandom", "not a regular file"),
    "dev-null": ("/dev/null", "not a regular file"),
    "folder": ("{d}/folder", "is a directory"),
    "fifo": ("{d}/fifo", "not a regular file"),
    "missing": ("{d}/nope.toml", "file not found"),
    "oversize": ("{d}/big.toml", "larger than 1024 KiB"),
    "garbage": ("{d}/garbage.toml", "not UTF-8"),
    "invalid": ("{d}/invalid.toml", "invalid TOML"),
    "bool": ("{d}/bool.toml", "controller.period_s must be a number, got true"),
    "tiny-period": ("{d}/tiny_period.toml", "period_s"),
}

NONREGULAR = {
    "dev-zero": ("/dev/zero", "not a regular file"),
    "dev-urandom": ("/dev/urandom", "not a regular file"),
    "dev-null": ("/dev/null", "not a regular file"),
    "folder": ("{d}/folder", "is a directory"),
    "fifo": ("{d}/fifo", "not a regular file"),
    "missing": ("{d}/nope.csv", "file not found"),
}

OUT_FILE = {
    "proc": ("/proc/x{ext}", "cannot write"),
    "proc-sub": ("/proc/nope/x{ext}", "cannot create"),
    "folder": ("{d}/folder{ext}", "is a directory"),
}
OUT_DIR = {
    "proc": ("/proc/x", "cannot create the folder"),
    "existing-file": ("{d}/existing.txt", "is an existing file"),
}
FILE_OUTPUTS = {
    "simulate-plot": (["simulate", "--plot"], ".png"),
    "simulate-csv": (["simulate", "--csv"], ".csv"),
    "kinematics-out": (["kinematics", "table", "--out"], ".csv"),
    "openloop-write-profile": (["identify", "openloop", "{d}/step.csv", "--write-profile"], ""),
    "openloop-plot": (["identify", "openloop", "{d}/step.csv", "--plot"], ".png"),
    "mode-plot": (["identify", "mode", "{d}/mode.csv", "--plot"], ".png"),
    "spectrum-plot": (
        ["identify", "spectrum", "{d}/tones.csv", "--column", "signal", "--plot"],
        ".png",
    ),
    "filter-plot": (["filter", "lowpass", "--wc", "82", "--plot"], ".png"),
    "point-plot": (["point", "--site", "10,10", "--sat", "0", "--plot"], ".png"),
    "montecarlo-plot": (["montecarlo", "--n", "2", "--plot"], ".png"),
    "serve-log": (["serve", "--port", "0", "--log"], ".jsonl"),
    "export": (["profile", "export"], ".toml"),
}
DIR_OUTPUTS = {
    "kinematics-plot-dir": ["kinematics", "table", "--plot-dir"],
    "report-out": ["report", "--out"],
    "analyze-plot-dir": ["analyze", "pi", "--plot-dir"],
}

DEGENERATE = [
    # filter notch
    (["filter", "notch", "--wn", "16", "--zeta", "0.05", "--poles", "20", "--T", "1e-12"], "T "),
    (["filter", "notch", "--wn", "16", "--zeta", "0.05", "--poles", "20", "--T", "0"], "T"),
    (["filter", "notch", "--wn", "16", "--zeta", "0.05", "--poles", "20", "--T", "2"], "T"),
    (["filter", "notch", "--wn", "16", "--zeta", "0.05", "--poles", "20", "--T", "nan"], "T"),
    (["filter", "notch", "--wn", "0", "--zeta", "0.05", "--poles", "20"], "wn"),
    (["filter", "notch", "--wn", "-1", "--zeta", "0.05", "--poles", "20"], "wn"),
    (["filter", "notch", "--wn", "1e300", "--zeta", "0.05", "--poles", "20"], "Nyquist"),
    (["filter", "notch", "--wn", "1e-300", "--zeta", "0.05", "--poles", "20"], "at least"),
    (["filter", "notch", "--wn", "16", "--zeta", "1", "--poles", "20"], "zeta"),
    (["filter", "notch", "--wn", "16", "--zeta", "-0.1", "--poles", "20"], "zeta"),
    (["filter", "notch", "--wn", "16", "--zeta", "nan", "--poles", "20"], "zeta"),
    (["filter", "notch", "--wn", "16", "--zeta", "0.05", "--poles", "1e-300"], "at least"),
    (["filter", "notch", "--wn", "16", "--zeta", "0.05", "--poles", "20,1e-300"], "n2"),
    (["filter", "notch", "--wn", "16", "--zeta", "0.05", "--poles", "0"], "n1"),
    (["filter", "notch", "--wn", "16", "--zeta", "0.05", "--poles", "1e308"], "notch pole"),
    # filter lowpass
    (["filter", "lowpass", "--wc", "1e-300", "--zeta", "0.7"], "wc_rad_s must be at least"),
    (["filter", "lowpass", "--wc", "0", "--zeta", "0.7"], "wc"),
    (["filter", "lowpass", "--wc", "nan", "--zeta", "0.7"], "wc"),
    (["filter", "lowpass", "--wc", "1e308", "--zeta", "0.7"], "Nyquist"),
    (["filter", "lowpass", "--wc", "82", "--zeta", "0"], "zeta"),
    (["filter", "lowpass", "--wc", "82", "--zeta", "1e300"], "zeta"),
    (["filter", "lowpass", "--wc", "82", "--zeta", "0.7", "--T", "1e-12"], "T "),
    (["filter", "lowpass", "--wc", "82", "--zeta", "0.7", "--T", "inf"], "T"),
    # analyze --plant
    (["analyze", "pi", "--plant", "1e308/1,1e308,0"], "coefficients must be within"),
    (["analyze", "pi", "--plant", "1e99/1,1e99,0"], "gain"),
    (["analyze", "pi", "--plant", "1/1e-99,1,0"], "gain"),
    (["analyze", "pi", "--plant", "1/1,1e7"], "pole at 1e+07 rad/s"),
    (["analyze", "pi", "--plant", "1,1e9/1,2,3"], "zero at"),
    (["analyze", "pi", "--plant", "1,2,3/1,2"], "improper"),
    (["analyze", "pi", "--plant", "0/1,1"], "numerator is zero"),
    (["analyze", "pi", "--plant", "1/0"], "denominator is zero"),
    (["analyze", "pi", "--plant", "nan/1,1"], "--plant"),
    (["analyze", "pi", "--plant", "abc"], "plant"),
    (["analyze", "pi", "--plant", "1/1,inf"], "--plant"),
    (["analyze", "pi", "--plant", "1e-200/1,1"], "coefficients must be within"),
    (["analyze", "pi", "--kp", "1e300"], "kp must be within"),
    # point
    (["point", "--site", "10,1e17", "--sat", "0"], "longitude_deg must be within -720..720"),
    (["point", "--site", "10,721", "--sat", "0"], "-720..720"),
    (["point", "--site", "10,-721", "--sat", "0"], "-720..720"),
    (["point", "--site", "91,0", "--sat", "0"], "latitude"),
    (["point", "--site", "-91,0", "--sat", "0"], "latitude"),
    (["point", "--site", "nan,0", "--sat", "0"], "--site"),
    (["point", "--site", "10,inf", "--sat", "0"], "--site"),
    (["point", "--site", "10", "--sat", "0"], "--site"),
    (["point", "--site", "10,10,1e9", "--sat", "0"], "height"),
    (["point", "--site", "10,10", "--sat", "1e17"], "-720..720"),
    (["point", "--site", "10,10", "--sat", "721"], "-720..720"),
    (["point", "--site", "10,10", "--sat", "abc"], "--sat"),
    # serve options (refused before listening)
    (["serve", "--host", "", "--port", "0"], "--host must not be empty"),
    (["serve", "--host", "  ", "--port", "0"], "--host must not be empty"),
    (["serve", "--idle-timeout", "1e308", "--port", "0"], "--idle-timeout must be within"),
    (["serve", "--idle-timeout", "0", "--port", "0"], "--idle-timeout must be within"),
    (["serve", "--idle-timeout", "-5", "--port", "0"], "--idle-timeout must be within"),
    (["serve", "--idle-timeout", "nan", "--port", "0"], "--idle-timeout must be within"),
    (["serve", "--idle-timeout", "86401", "--port", "0"], "0..86400 s"),
    (["serve", "--command-timeout", "0", "--port", "0"], "--command-timeout must be within"),
    (["serve", "--command-timeout", "1e9", "--port", "0"], "--command-timeout must be within"),
    (["serve", "--log-rate", "0", "--port", "0"], "--log-rate needs --log"),
    (["serve", "--log-rate", "5", "--port", "0"], "--log-rate needs --log"),
    (["serve", "--speed", "0", "--port", "0"], "--speed"),
    (["serve", "--port", "70000"], "--port must be within"),
    (["serve", "--max-clients", "0", "--port", "0"], "--max-clients"),
    # identify options
    (
        ["identify", "openloop", "{d}/step.csv", "--method", "thesis", "--linear-from", "-1"],
        "--linear-from must be >= 0",
    ),
    (["identify", "openloop", "{d}/step.csv", "--linear-from", "nan"], "--linear-from"),
    (["identify", "openloop", "{d}/step.csv", "--pwm", "0"], "--pwm must not be 0"),
    (["identify", "openloop", "{d}/step.csv", "--pwm", "abc"], "--pwm"),
    (["identify", "openloop", "{d}/step.csv", "--pwm", "1,2"], "--pwm needs one amplitude"),
    (["identify", "openloop", "{d}/step.csv", "--method", "bogus"], "--method must be one of"),
    (
        ["identify", "openloop", "{d}/ms_step.csv", "--time-col", "t_ms"],
        "implausible against profile SF1200",
    ),
    (
        ["identify", "openloop", "{d}/ms_step.csv", "--time-col", "t_ms"],
        "try --time-scale 0.001",
    ),
    (["identify", "spectrum", "{d}/const.csv", "--column", "accel"], "has no spectral peak"),
    (["identify", "spectrum", "{d}/tones.csv", "--column", "signal", "--n-peaks", "0"], "1..100"),
    (["identify", "spectrum", "{d}/tones.csv", "--column", "signal", "--n-peaks", "999"], "1..100"),
    (["identify", "spectrum", "{d}/tones.csv", "--column", "signal", "--split-hz", "-1"], "split"),
    (["identify", "spectrum", "{d}/tones.csv", "--column", "signal", "--split-hz", "nan"], "split"),
    (["identify", "spectrum", "{d}/tones.csv", "--column", "nope"], "no column 'nope'"),
    (["identify", "mode", "{d}/mode.csv", "--method", "bogus"], "--method must be one of"),
    (["identify", "mode", "{d}/const.csv", "--column", "accel"], "constant"),
    (["identify", "deadzone", "{d}/step.csv", "--hold", "0"], "--hold must be > 0"),
    (["identify", "deadzone", "{d}/step.csv", "--tol-bits", "-1"], "--tol-bits"),
    (["identify", "deadzone", "{d}/step.csv", "--kp", "1e308"], "--kp must be within"),
    (["identify", "deadzone", "{d}/step.csv", "--kp", "0"], "--kp must be within"),
    (["identify", "deadzone", "{d}/step.csv", "--target", "nan"], "--target must be a finite"),
    (["identify", "deadzone", "{d}/step.csv", "--target", "1e308"], "operating range of SF1200"),
    (["identify", "openloop", "{d}/step.csv", "--pwm", "1e308"], "u_max_bits of profile SF1200"),
    (["identify", "openloop", "{d}/step.csv", "--linear-from", "2"], "--method thesis only"),
    (["identify", "spectrum", "{d}/mode.csv", "--column", "time_s"], "a straight line"),
    (
        ["identify", "spectrum", "{d}/mode.csv", "--column", "accel", "--split-hz", "1e308"],
        "below the Nyquist frequency",
    ),
    (["point", "--site", "10,10", "--sat", "0", "--heading", "1e308"], "heading_deg must be"),
]


def _cases():
    cases = []
    for name, (_, frag) in _bad_csvs().items():
        for cmd, argv in IDENTIFY.items():
            cases.append((f"csv-{name}-{cmd}", [*argv, f"{{d}}/{name}"], frag))
    for kind, (path, frag) in NONREGULAR.items():
        for cmd, argv in IDENTIFY.items():
            cases.append((f"log-{kind}-{cmd}", [*argv, path], frag))
    for scale in ("0", "-1", "nan", "1e300", "inf"):
        for cmd, argv in IDENTIFY.items():
            file = "{d}/tones.csv" if cmd == "spectrum" else "{d}/step.csv"
            extra = ["--column", "signal"] if cmd == "spectrum" else []
            argv2 = [a for a in argv if a not in ("--column", "accel")] if extra else argv
            cases.append(
                (
                    f"time-scale-{scale}-{cmd}",
                    [*argv2, file, *extra, "--time-scale", scale],
                    "time_scale must be within",
                )
            )
    for kind, (path, frag) in PROFILE_KINDS.items():
        for cmd, argv in PROFILE_USERS.items():
            cases.append((f"profile-{kind}-{cmd}", [*argv, "--profile", path], frag))
    for i, (section, key, kind) in enumerate(_scalar_fields()):
        what = "an integer" if kind is int else "a number"
        cases.append(
            (
                f"bool-{section}.{key}",
                ["profile", "show", "--profile", f"{{d}}/bool_{i}.toml"],
                f"{section}.{key} must be {what}, got true",
            )
        )
        cases.append(
            (
                f"str-{section}.{key}",
                ["profile", "show", "--profile", f"{{d}}/str_{i}.toml"],
                f"{section}.{key} must be {what}, got '1'",
            )
        )
    for name in PERIODS:
        cases.append(
            (
                f"period-{name}",
                ["simulate", "--profile", f"{{d}}/period_{name}.toml"],
                "controller.period_s",
            )
        )
    cases.append(
        (
            "profile-unknown-section",
            ["profile", "show", "--profile", "{d}/section_int.toml"],
            "unknown section [controllerx]; missing section [controller]",
        )
    )
    for name, frag in SCENARIO_MSG.items():
        cases.append(
            (f"scenario-{name}", ["simulate", "--scenario", f"{{d}}/sc_{name}.toml"], frag)
        )
    for kind, (path, frag) in {**NONREGULAR, "oversize": ("{d}/big.toml", "larger than")}.items():
        cases.append((f"scenario-{kind}", ["simulate", "--scenario", path], frag))
        cases.append((f"spread-{kind}", ["montecarlo", "--n", "2", "--spread", path], frag))
        cases.append(
            (
                f"catalog-{kind}",
                ["point", "--site", "10,10", "--sat", "0", "--catalog", path],
                frag,
            )
        )
    for name, (argv, ext) in FILE_OUTPUTS.items():
        for kind, (path, frag) in OUT_FILE.items():
            cases.append((f"out-{name}-{kind}", [*argv, path.format(ext=ext, d="{d}")], frag))
    for name, argv in DIR_OUTPUTS.items():
        for kind, (path, frag) in OUT_DIR.items():
            cases.append((f"outdir-{name}-{kind}", [*argv, path], frag))
    for i, (argv, frag) in enumerate(DEGENERATE):
        cases.append((f"value-{i:02d}-{'-'.join(argv[:2])}", argv, frag))
    return cases


CASES = _cases()


@pytest.fixture(autouse=True)
def _no_hang():
    def boom(*_):
        raise TimeoutError(f"a case ran over {HANG_S} s")

    old = signal.signal(signal.SIGALRM, boom)
    signal.alarm(HANG_S)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def test_the_suite_has_at_least_300_cases():
    assert len(CASES) >= 300
    assert len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("args, fragment", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_one_clear_line_and_exit_2(capsys, monkeypatch, d, args, fragment):
    monkeypatch.chdir(d)
    argv = [a.replace("{d}", str(d)) for a in args]
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Traceback" not in out
    assert code == 2, (code, err)
    assert out == "", out
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert fragment.replace("{d}", str(d)) in err, err


def test_no_case_took_more_than_1_gib():
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # kB on Linux
    assert rss < MAX_RSS_BYTES, f"peak RSS {rss / 2**20:.0f} MiB"


def test_unwritable_outputs_are_found_before_the_work_is_done(capsys, d, monkeypatch):
    """The check happens when options are parsed: a failing --csv leaves no partial file
    and no simulation time is spent (the message comes before any result)."""
    monkeypatch.chdir(d)
    code = main(["simulate", "--duration", "3600", "--csv", "/proc/x.csv"])
    _, err = capsys.readouterr()
    assert code == 2 and "cannot write" in err


def test_a_writable_output_is_left_as_it_was(d):
    from vsatctl.fileio import check_writable_output

    p = d / "existing.txt"
    before = p.read_text()
    check_writable_output(p, "--out")
    assert p.read_text() == before
    fresh = d / "fresh" / "x.csv"
    check_writable_output(fresh, "--out")
    assert not fresh.exists() and fresh.parent.is_dir()


def test_values_that_are_fine_still_pass(capsys, d):
    """The bounds are not too tight: a POSIX-time log, a 1e11 gain plant, a 720-deg site."""
    t0 = 1.7e9
    log = synthetic.openloop_step_log(noise_bits=0.5, seed=2, t_start_s=t0)
    write_log(d / "posix.csv", log)
    assert main(["identify", "openloop", str(d / "posix.csv"), "--json"]) == 0
    assert main(["analyze", "pi", "--plant", "1e11/1,1e5,0", "--json"]) == 0
    assert main(["point", "--site", "10,720", "--sat", "0", "--json"]) == 0
    capsys.readouterr()


def test_a_ms_log_identifies_with_time_scale(capsys, d):
    import json

    code = main(
        [
            "identify",
            "openloop",
            str(d / "ms_step.csv"),
            "--time-col",
            "t_ms",
            "--time-scale",
            "0.001",
            "--json",
        ]
    )
    out, _ = capsys.readouterr()
    r = json.loads(out)
    # synthetic.openloop_step_log defaults: c = 1.5, a = 20 1/s (noise 0.5 BITS)
    assert code == 0 and r["c"] == pytest.approx(1.5, rel=0.01)
    assert r["a"] == pytest.approx(20.0, rel=0.05)


def test_the_wrapped_site_gives_the_same_pointing(capsys):
    import json

    main(["point", "--site", "10,280", "--sat", "0", "--json"])
    a = json.loads(capsys.readouterr()[0])
    main(["point", "--site", "10,-80", "--sat", "0", "--json"])
    b = json.loads(capsys.readouterr()[0])
    assert a["elevation_deg"] == pytest.approx(b["elevation_deg"], abs=1e-9)
    assert a["visible"] and b["visible"]


def test_comment_lines_among_the_rows_keep_exact_line_numbers(d):
    from vsatctl.errors import DataError
    from vsatctl.ident.io import read_log

    rows = [f"{i * 0.01:.2f},{i}" for i in range(30)]
    rows.insert(10, "# a note")
    rows.insert(11, "")
    rows.append("0.05,1")  # back in time, on file line 34
    (d / "notes.csv").write_text("time_s,x\n" + "\n".join(rows) + "\n")
    with pytest.raises(DataError, match="line 34, column 'time_s'.*on line 33"):
        read_log(d / "notes.csv", ["x"])


def test_an_output_that_fails_after_its_check_is_still_one_line(capsys, d, monkeypatch):
    """A disk that fills up during the run: the OSError at the end becomes one line too."""
    import errno

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr("vsatctl.fileio.os.fsync", full)
    code = main(["profile", "export", str(d / "late.toml")])
    _, err = capsys.readouterr()
    assert code == 2 and "No space left on device" in err and "late.toml" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (d / "late.toml").exists() and not list(d.glob(".late.toml.*"))


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["identify", "openloop", "/dev/zero"], "not a regular file"),
        (["identify", "openloop", "/dev/urandom"], "not a regular file"),
        (["profile", "show", "--profile", "/dev/zero"], "not a regular file"),
        (["simulate", "--scenario", "/dev/zero"], "not a regular file"),
    ],
    ids=["openloop-zero", "openloop-urandom", "profile-zero", "scenario-zero"],
)
def test_the_unbounded_reads_of_the_issue_in_a_real_process(args, fragment):
    """As the user runs them: a separate process, its time and peak memory measured."""
    import subprocess
    import sys
    import time

    t0 = time.monotonic()
    p = subprocess.Popen(
        [sys.executable, "-m", "vsatctl", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    try:
        out, err = p.communicate(timeout=HANG_S)
    finally:
        p.kill()
    assert time.monotonic() - t0 < HANG_S
    assert p.returncode == 2 and fragment in err.decode() and "Traceback" not in err.decode()
    # the child's peak RSS (Linux: at least the parent's at fork, so an upper bound)
    assert resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024 < MAX_RSS_BYTES
