"""Issue 30: families of bad input, generated rather than listed one by one.

Each family is refused with one line on stderr naming the input, exit 2, nothing on stdout,
within 30 s and 1 GiB of resident memory.  The command line runs out of process (``python -m
vsatctl``, its peak memory read from ``wait4``); where a family has thousands of members
(every byte-prefix of the built-in profile, every script's digits) the members run through
the same functions in process and a sample runs out of process.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
import unicodedata
from pathlib import Path

import pytest

from vsatctl import ProfileError
from vsatctl.cli.common import check_host, plain_float
from vsatctl.cli.main import main
from vsatctl.errors import ConfigError
from vsatctl.fileio import TOML_MAX_DEPTH
from vsatctl.ident import synthetic
from vsatctl.ident.io import MAX_LOG_BYTES, read_log
from vsatctl.profile import builtin_profile_text, profile_from_toml
from vsatctl.server.rotctld_parser import ArgumentError, scan_float

HANG_S = 30
MAX_RSS_BYTES = 1 << 30
BUILTIN = builtin_profile_text()


def vsatctl(*args: str, timeout: float = HANG_S) -> tuple[int, str, str, int]:
    """``python -m vsatctl ARGS``: (exit status, stdout, stderr, peak RSS in bytes)."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        proc = subprocess.Popen(
            [sys.executable, "-m", "vsatctl", *args],
            stdin=subprocess.DEVNULL, stdout=out, stderr=err,
            env={**os.environ, "COLUMNS": "200"},
        )  # fmt: skip
        deadline = time.monotonic() + timeout
        while True:  # wait4, not Popen.wait: it gives the child's own peak memory
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() > deadline:
                proc.kill()
                os.wait4(proc.pid, 0)
                proc.returncode = -9
                pytest.fail(f"vsatctl {' '.join(args)} ran longer than {timeout:g} s")
            time.sleep(0.02)
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return proc.returncode, out.read().decode(), err.read().decode(), usage.ru_maxrss * 1024


def refused(*args: str, fragment: str = "", timeout: float = HANG_S) -> str:
    code, out, err, rss = vsatctl(*args, timeout=timeout)
    lines = err.strip().splitlines()
    assert code == 2, (code, err[-2000:])
    assert out == "" and len(lines) == 1 and "Traceback" not in err, err[-2000:]
    assert fragment in err, err
    assert rss < MAX_RSS_BYTES, rss
    return lines[0]


# --- truncated profiles --------------------------------------------------------------------


def test_every_byte_prefix_of_the_built_in_profile_is_refused():
    """The whole family (about 12 000 prefixes), through the function a file goes through."""
    loaded = []
    for n in range(len(BUILTIN)):
        try:
            profile_from_toml(BUILTIN[:n], source="P")
        except ProfileError as err:
            assert "\n" not in str(err) and str(err).startswith("profile P: "), (n, err)
        else:
            loaded.append(n)
    assert loaded == [], f"{len(loaded)} prefixes load, e.g. {BUILTIN[: loaded[0]][-60:]!r}"
    assert profile_from_toml(BUILTIN, source="P").name == "SF1200"


def test_every_line_prefix_is_refused_by_profile_show(tmp_path, capsys):
    """Every prefix ending at a line break, through the command line in process."""
    p = tmp_path / "p.toml"
    ends = [i + 1 for i, ch in enumerate(BUILTIN) if ch == "\n"][:-1]
    for n in [0, *ends]:
        p.write_text(BUILTIN[:n])
        code = main(["profile", "show", "--profile", str(p)])
        out, err = capsys.readouterr()
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, (n, err)
        assert f"profile {p}: " in err


def _cuts() -> dict[str, int]:
    """A sample of prefixes: at each section's header, inside a value, before the end."""
    cuts = {f"before [{s}]": BUILTIN.index(f"\n[{s}]") + 1 for s in ("linkage", "loop", "specs")}
    cuts["inside a value"] = BUILTIN.index("crank_m = 0.1176") + len("crank_m = 0.1")
    last = BUILTIN.rindex("windup_u_bits = 255.0")
    cuts["last value cut"] = last + len("windup_u_bits = 25")
    cuts["no final newline"] = len(BUILTIN) - 1
    cuts["empty"] = 0
    return cuts


@pytest.mark.parametrize("name, n", _cuts().items(), ids=list(_cuts()))
def test_a_truncated_profile_is_one_line_out_of_process(tmp_path, name, n):
    p = tmp_path / "p.toml"
    p.write_text(BUILTIN[:n])
    line = refused("profile", "show", "--profile", str(p), fragment=f"profile {p}: ")
    assert ("missing" in line) or ("line break" in line) or ("invalid TOML" in line), line


def test_the_whole_file_and_stated_defaults_load(tmp_path):
    p = tmp_path / "p.toml"
    p.write_text(BUILTIN)
    code, out, err, _ = vsatctl("profile", "show", "--profile", str(p), "--json")
    assert code == 0 and '"SF1200"' in out, err
    # a file that means to take the defaults of a section says so
    cut = BUILTIN[: BUILTIN.index("\n[specs]") + 1]
    p.write_text('defaults = ["specs"]\n' + cut)
    code, out, err, _ = vsatctl("profile", "show", "--profile", str(p), "--json")
    assert code == 0 and '"windup_u_bits": 255.0' in out, err
    p.write_text('defaults = ["spec"]\n' + cut)
    refused("profile", "show", "--profile", str(p), fragment="unknown section(s) spec")


# --- deeply nested TOML --------------------------------------------------------------------


def _deep(kind: str, depth: int = 1000) -> str:
    if kind == "array":
        return "a = " + "[" * depth + "]" * depth + "\n"
    if kind == "inline-table":
        return "a = " + "{b = " * depth + "1" + "}" * depth + "\n"
    return "[" + ".".join(["a"] * depth) + "]\nb = 1\n"  # dotted table header


FILES = {  # the option that reads a TOML file, and the command around it
    "profile": ["profile", "show", "--profile"],
    "scenario": ["simulate", "--scenario"],
    "spread": ["montecarlo", "--n", "2", "--spread"],
    "catalogue": ["point", "--site", "45,7", "--all", "--catalog"],
}
DEEP = [(f, k) for f in FILES for k in ("array", "inline-table", "header")]


@pytest.mark.parametrize("what, kind", DEEP, ids=[f"{f}-{k}" for f, k in DEEP])
def test_toml_nested_a_thousand_levels_is_one_line(tmp_path, what, kind):
    p = tmp_path / f"{what}.toml"
    p.write_text(_deep(kind))
    refused(*FILES[what], str(p), fragment=f"nested more than {TOML_MAX_DEPTH} levels")


def test_nesting_within_the_bound_is_judged_as_usual(tmp_path):
    p = tmp_path / "p.toml"
    p.write_text(_deep("array", TOML_MAX_DEPTH - 1))
    refused("profile", "show", "--profile", str(p), fragment="unknown section")


# --- CSV logs ------------------------------------------------------------------------------

HEAD = "time_s,position_bits,u_bits"


def _good_rows() -> list[str]:
    log = synthetic.openloop_step_log(noise_bits=0.5, seed=4)
    return [
        f"{t:.3f},{y:g},{u:g}"
        for t, y, u in zip(log.time_s, log["position_bits"], log["u_bits"], strict=True)
    ]


ROWS = _good_rows()


def _csv(rows, *, head=HEAD, end="\n", sep="\n") -> str:
    return sep.join([head, *rows]) + end


def _with(i: int, row: str) -> list[str]:
    return [*ROWS[:i], row, *ROWS[i + 1 :]]


def _small_csvs() -> dict[str, tuple[str, str]]:
    """name -> (content, fragment of the message)."""
    mid = len(ROWS) // 2
    t = [r.split(",", 1)[0] for r in ROWS]
    out = {
        "cr_only": (_csv(ROWS, sep="\r", end="\r"), "carriage return without a line feed"),
        "cr_in_body": (_csv([*ROWS[:mid], ROWS[mid] + "\r" + ROWS[mid + 1], *ROWS[mid + 2 :]]),
                       "carriage return without a line feed"),
        "header_200kB": (_csv([r + ",1" for r in ROWS], head=HEAD + "," + "x" * 200_000),
                         "not a CSV header"),
        "step_1e-300": (_csv([f"{i}e-300,{r.split(',', 1)[1]}" for i, r in enumerate(ROWS)]),
                        "below 1e-09 s"),
        "step_1e-12": (_csv([f"{i}e-12,{r.split(',', 1)[1]}" for i, r in enumerate(ROWS)]),
                       "below 1e-09 s"),
        "blank_no_rows": (HEAD + "\n" + "\n" * 1000, "0 data rows"),
    }  # fmt: skip
    for where, i in (("first", 0), ("middle", mid), ("last", len(ROWS) - 1)):
        out[f"extra_field_{where}"] = (_csv(_with(i, ROWS[i] + ",7")), f"line {i + 2} has 4")
        out[f"repeated_time_{where}"] = (
            _csv(_with(max(i, 1), f"{t[max(i, 1) - 1]},{ROWS[max(i, 1)].split(',', 1)[1]}")),
            "does not increase",
        )
    out["all_times_equal"] = (_csv([f"0.5,{r.split(',', 1)[1]}" for r in ROWS]), "not increase")
    return out


SMALL = _small_csvs()


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("logs")
    for name, (content, _) in SMALL.items():
        (d / f"{name}.csv").write_text(content, newline="")
    return d


@pytest.mark.parametrize("name", SMALL, ids=list(SMALL))
def test_a_bad_log_is_one_line_in_process(logs, name):
    with pytest.raises(Exception) as info:
        read_log(logs / f"{name}.csv", ["position_bits", "u_bits"])
    assert info.type.__name__ == "DataError" and "\n" not in str(info.value)
    assert SMALL[name][1] in str(info.value), str(info.value)


IDENTIFY = {  # the identify commands that take a log, with the options they need
    "openloop": ["identify", "openloop", "--pwm", "150"],
    "deadzone": ["identify", "deadzone"],
    "spectrum": ["identify", "spectrum", "--column", "position_bits"],
}
CLI_CASES = [(n, c) for n in SMALL for c in IDENTIFY if c == "openloop" or "extra" in n
             or "repeated" in n]  # fmt: skip


@pytest.mark.parametrize("name, command", CLI_CASES, ids=[f"{n}-{c}" for n, c in CLI_CASES])
def test_a_bad_log_is_one_line_for_identify(logs, name, command):
    refused(*IDENTIFY[command], str(logs / f"{name}.csv"), fragment=SMALL[name][1])


def test_a_log_beyond_the_size_bound_is_refused_before_reading(tmp_path):
    p = tmp_path / "sparse.csv"
    with open(p, "wb") as fh:
        fh.write((HEAD + "\n").encode())
        fh.truncate(2 << 30)  # 2 GiB, sparse: nothing written, nothing to read
    line = refused("identify", "openloop", "--pwm", "150", str(p), fragment="2048 MiB")
    assert f"{MAX_LOG_BYTES >> 20} MiB" in line


@pytest.fixture(scope="module")
def padded(tmp_path_factory) -> Path:
    """50 MB of blank lines, and of comment lines, before a good log's rows."""
    d = tmp_path_factory.mktemp("padded")
    body = "\n".join(ROWS) + "\n"
    with open(d / "blank.csv", "w") as fh:
        fh.write(HEAD + "\n" + "\n" * 50_000_000 + body)
    with open(d / "comments.csv", "w") as fh:
        fh.write(HEAD + "\n" + "# note\n" * 7_000_000 + body)
    with open(d / "blank_only.csv", "w") as fh:
        fh.write(HEAD + "\n" + " ,\n" * 17_000_000)
    return d


@pytest.mark.parametrize("name", ["blank", "comments"])
def test_50_mb_of_padding_reads_in_bounded_memory(padded, name):
    code, out, err, rss = vsatctl("identify", "openloop", "--pwm", "150", "--json",
                                  str(padded / f"{name}.csv"), timeout=60)  # fmt: skip
    assert code == 0, err
    # within the 1 GB (0.25 GB for the padding itself; a cold numba cache compiles
    # the kernels in the same process, ~0.75 GB at the peak in a fresh clone)
    assert rss < MAX_RSS_BYTES, rss
    # the lines of the rows are still their file lines
    log = read_log(padded / f"{name}.csv", ["position_bits"])
    assert log.line(0) == (50_000_002 if name == "blank" else 7_000_002)
    assert log.line(len(log) - 1) == log.line(0) + len(ROWS) - 1


def test_50_mb_of_blank_lines_and_no_row_is_one_line(padded):
    refused("identify", "openloop", "--pwm", "150", str(padded / "blank_only.csv"),
            fragment="0 data rows")  # fmt: skip


# --- numbers and names on the command line -------------------------------------------------


def _other_digits() -> list[str]:
    """A five of every script's decimal digits but ASCII's (full-width, Arabic-Indic, ...)."""
    return sorted(
        {
            ch
            for cp in range(0x80, 0x20000)
            if unicodedata.category(ch := chr(cp)) == "Nd" and unicodedata.digit(ch) == 5
        }
    )


OTHER_DIGITS = _other_digits()


def test_every_script_s_digits_are_refused_by_the_number_parser():
    assert len(OTHER_DIGITS) > 50
    for d in OTHER_DIGITS:
        for text in (d, f"4{d}", f"{d}.5", f"1e{d}"):
            with pytest.raises(ValueError):
                plain_float(text)
    for text in ("1_0", "0x10", "0b101", "١٢", "½", "²", "1,5", ""):
        with pytest.raises(ValueError):
            plain_float(text)
    assert [plain_float(t) for t in ("45", "-7.5", "+.5", "1e3", " 2 ")] == [45, -7.5, 0.5, 1e3, 2]


SITES = ["４５,７", "٤٥,7", "४५,7", "45,٧", "45,7,١٠٠", "1_0,7", "45,7,1_0", "45N,７E"]


@pytest.mark.parametrize("site", SITES)
def test_a_site_in_other_digits_is_refused_not_read_as_another_site(site):
    refused("point", "--site", site, "--sat", "19.2", fragment="--site")


@pytest.mark.parametrize("sat", ["１９.２", "19_2", "١٩E"])
def test_a_satellite_longitude_in_other_digits_is_refused(sat):
    refused("point", "--site", "45,7", "--sat", sat, fragment="--sat must be a longitude")


BAD_HOSTS = ["a" * 64, "a" * 64 + ".example.org", ".".join(["a" * 63] * 5), "bad host",
             "ünï.example", "-x.example", "x-.example", "a..b", "[::1", "1.2.3.4:5"]  # fmt: skip


def test_the_host_check_refuses_every_bad_host_and_keeps_good_ones():
    for host in BAD_HOSTS:
        with pytest.raises(ConfigError, match="--host must be"):
            check_host("--host", host)
    for host in ("127.0.0.1", "::1", "[::1]", "localhost", "antenna-1.example.org.",
                 "xn--n3h.example", "a" * 63):  # fmt: skip
        assert check_host("--host", host) == host


@pytest.mark.parametrize("host", BAD_HOSTS[:3] + ["ünï.example"], ids=range(4))
def test_serve_refuses_a_bad_host_at_once(host):
    refused("serve", "--host", host, "--port", "0", fragment="--host must be")


def test_a_scheduler_host_with_a_64_character_label_is_one_line():
    pytest.importorskip("distributed", reason="--scheduler needs Dask's distributed")
    refused("montecarlo", "--n", "2", "--scheduler", f"tcp://{'a' * 64}.example:8786",
            fragment="expected tcp://HOST:PORT")  # fmt: skip


@pytest.mark.parametrize("seed", ["-1", "-9999999999", str(2**64)])
def test_firmware_sil_refuses_a_negative_or_huge_seed(seed):
    refused("firmware", "sil", "--n", "1", "--seed", seed, fragment="seed must be")


# --- the daemon's numbers ------------------------------------------------------------------

#: (argument, rotctld's reading: a value, or None for RPRT -1), as sscanf("%f") reads them
#: (checked against Hamlib's rotctld by tests/test_rotctld_conformance.py)
ROTCTLD_NUMBERS = [
    ("0x", None), ("-0x", None), ("+0X", None), ("0xg", None), ("0x_1", None),
    ("0x10", 16.0), ("0x.", 0.0), ("1e", 1.0), ("1e+", 1.0), ("1.5e", 1.5),
    ("1_0", 1.0), ("0b101", 0.0), ("0o7", 0.0), ("1e1", 10.0), ("2;p", 2.0),
]  # fmt: skip


@pytest.mark.parametrize("text, value", ROTCTLD_NUMBERS, ids=[t for t, _ in ROTCTLD_NUMBERS])
def test_the_daemon_reads_numbers_as_rotctld(text, value):
    if value is None:
        with pytest.raises(ArgumentError):
            scan_float(text)
    else:
        assert scan_float(text) == value


# --- a heavier dish: the dead zone's message names the sample and the fix --------------------


def _heavy_text() -> str:
    text = BUILTIN.replace("mass_kg = 36.0 ", "mass_kg = 85.0 ", 1)
    return text.replace("wind_area_m2 = 1.5 ", "wind_area_m2 = 2.6 ", 1)


def test_a_heavier_dish_names_the_sample_the_field_and_a_value_that_passes(tmp_path):
    import re

    p = tmp_path / "heavy.toml"
    p.write_text(_heavy_text())
    line = refused("montecarlo", "--n", "20", "--profile", str(p), fragment="sample ", timeout=60)
    assert "antenna_mass_kg 85" in line and "deadzone_up_bits" in line, line
    m = re.search(r"\[friction\] (deadzone_\w+) must lie (above|below) (-?[\d.]+) bits here "
                  r"\(e\.g\. (-?\d+)\)", line)  # fmt: skip
    assert m, line


def test_the_value_the_message_suggests_passes():
    import re

    from vsatctl.plant.friction import JackFriction

    heavy = profile_from_toml(_heavy_text(), source="heavy")
    light = heavy.replace(friction={"deadzone_up_bits": 15.0})
    with pytest.raises(ConfigError) as info:
        JackFriction.from_profile(light)
    m = re.search(r"\[friction\] deadzone_up_bits must lie above [\d.]+ bits here \(e\.g\. (\d+)\)",
                  str(info.value))  # fmt: skip
    assert m and str(info.value).startswith("profile SF1200: "), str(info.value)
    JackFriction.from_profile(light.replace(friction={"deadzone_up_bits": float(m.group(1))}))


def test_a_written_copy_of_a_profile_with_stated_defaults_loads(tmp_path):
    from vsatctl.ident.profile_write import write_identified_profile

    base = tmp_path / "base.toml"
    base.write_text('defaults = ["specs"]\n' + BUILTIN[: BUILTIN.index("\n[specs]") + 1])
    for updates in ({"friction": {"deadzone_up_bits": 31.0}}, {"specs": {"dish_diameter_m": 1.3}}):
        out = tmp_path / f"out_{len(list(tmp_path.iterdir()))}.toml"
        p = write_identified_profile(out, updates, base=base, note="test")
        section, fields = next(iter(updates.items()))
        assert getattr(p, section).model_dump().items() >= fields.items()
