"""Every command the README shows runs out of process (issue 28, item 6; DESIGN: Tests).

The README's fenced code blocks are parsed for command lines (``vsatctl ...`` or
``$ vsatctl ...``, with ``\\`` continuations); each block runs in a fresh folder holding a copy
of ``examples/``, its commands in order, as ``sys.executable -m vsatctl ...`` with a timeout.
A command fails on a non-zero exit or a ``Traceback`` on stderr. A figure quoted in a command's
comment (``# settling (2 %) 6.27 s``) must be printed by it: every number of the comment is
matched, at the comment's precision, by a number of the output.

Blocking and long-running commands run in a bounded form, each with its reason (``SPECIAL``);
commands whose tools are missing are skipped with the reason. The test asserts that the
commands run plus the commands skipped with a reason are all the README's commands (100 %).
The Python blocks run as scripts. The Quick start's two lines are the install and test commands
(not ``vsatctl`` lines): a separate test keeps them two and unchanged in meaning.
"""

from __future__ import annotations

import concurrent.futures
import os
import pathlib
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
TIMEOUT_S = 400  # one command, on a loaded 2-core machine (the report takes 1-2.5 min)
NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[-+]?\d+)?(?![\w])", re.IGNORECASE)

#: commands (by their leading words) not run as written, and why; the value is the bounded form
#: that runs instead: "help" (its --help), "serve" or "pty" (started, driven, stopped by SIGINT)
SPECIAL = {
    ("bench",): ("help", "times a cold numba compile into an empty cache (20 s to 2 min) and the "
                         "python-control baselines; tests/test_cli_bench.py covers its figures"),
    ("serve",): ("serve", "blocks until SIGINT: started on --port 0, driven over TCP (P, p), "
                          "stopped with SIGINT, which must exit 0"),
    ("report",): ("own", "the whole design study (1-2.5 min on 2 cores, 5 min beside another "
                         "test run): run by test_readme_report_runs, on its own"),
    ("firmware", "run"): ("pty", "blocks until SIGINT: started, its pty path read from its first "
                                 "line and put into the block's later commands, then SIGINT"),
}

#: commands that fail today for a reason outside the README, each with the reason: run, and
#: expected to fail (exit non-zero); one that starts passing is reported, to be taken off here
KNOWN_BROKEN: dict[tuple[str, ...], str] = {}  # README commands that fail today (none)

#: commands that need the AVR toolchain / simavr (skipped with this reason when missing)
NEEDS_AVR = (("firmware", "build"), ("firmware", "pil"), ("firmware", "run"), ("record",),
             ("experiment",))
PTY_PLACEHOLDER = "/dev/pts/3"


@dataclass
class Command:
    line: int
    argv: list[str]  # after "vsatctl"
    comment: str
    text: str


@dataclass
class Block:
    line: int
    lang: str
    commands: list[Command] = field(default_factory=list)
    code: str = ""


def _comment(raw: str) -> tuple[str, str]:
    """Split an unquoted ``#`` comment off a shell line."""
    quote = None
    for i, ch in enumerate(raw):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or raw[i - 1].isspace()):
            return raw[:i].rstrip(), raw[i + 1:].strip()
    return raw.rstrip(), ""


def parse_readme(text: str) -> tuple[list[Block], list[str]]:
    """The fenced blocks (commands or Python code) and the Quick start's lines."""
    blocks, quick = [], []
    lines = text.splitlines()
    section = ""
    i = 0
    while i < len(lines):
        ln = lines[i]
        if ln.startswith("## "):
            section = ln[3:].strip()
        m = re.match(r"^```(\w*)\s*$", ln)
        if not m:
            i += 1
            continue
        block = Block(i + 1, m.group(1))
        body = []
        i += 1
        while i < len(lines) and not lines[i].startswith("```"):
            body.append((i + 1, lines[i]))
            i += 1
        i += 1
        if section == "Quick start":
            quick += [b for _, b in body if b.strip()]
            continue
        if block.lang == "python":
            block.code = "\n".join(b for _, b in body)
            blocks.append(block)
            continue
        j = 0
        while j < len(body):
            no, raw = body[j]
            cmd, comment = _comment(raw)
            while cmd.endswith("\\") and j + 1 < len(body):
                j += 1
                more, more_comment = _comment(body[j][1])
                cmd = cmd[:-1].rstrip() + " " + more.strip()
                comment = " ".join(c for c in (comment, more_comment) if c)
            j += 1
            stripped = cmd.strip()
            if stripped.startswith("$ "):
                stripped = stripped[2:]
            if not stripped.startswith("vsatctl "):
                continue
            stripped = stripped.removesuffix("&").strip()
            argv = shlex.split(stripped)[1:]
            block.commands.append(Command(no, argv, comment, stripped))
        if block.commands:
            blocks.append(block)
    return blocks, quick


def _special(argv):
    for key, value in SPECIAL.items():
        if tuple(argv[: len(key)]) == key:
            return value
    return None


def _known_broken(argv):
    for key, reason in KNOWN_BROKEN.items():
        if tuple(argv[: len(key)]) == key:
            return reason
    return None


def _avr_missing() -> str | None:
    from vsatctl.firmware.toolchain import ToolchainError, avr_tools, simavr_flags

    try:
        avr_tools()
        simavr_flags()
    except ToolchainError as err:
        return str(err)
    return None


def _needs_avr(argv) -> bool:
    return any(tuple(argv[: len(k)]) == k for k in NEEDS_AVR)


def _numbers(text: str) -> list[str]:
    return NUMBER.findall(text.replace("−", "-"))


def _figures_missing(comment: str, output: str) -> list[str]:
    """Numbers of the comment no number of the output equals at the comment's precision."""
    printed = [float(x) for x in _numbers(output)]
    missing = []
    for q in _numbers(comment):
        digits = len(q.split(".")[1]) if "." in q and "e" not in q.lower() else 0
        want = float(q)
        tol = 0.5 * 10 ** (-digits) + 1e-12
        if not any(abs(p - want) <= tol or abs(abs(p) - abs(want)) <= tol for p in printed):
            missing.append(q)
    return missing


def _env():
    env = dict(os.environ)
    src = str(ROOT / "src")
    env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "") if env.get(
        "PYTHONPATH") else src
    env.setdefault("MPLBACKEND", "Agg")
    return env


def _run(argv, cwd, timeout=TIMEOUT_S):
    return subprocess.run([sys.executable, "-m", "vsatctl", *argv], cwd=cwd, env=_env(),
                          capture_output=True, text=True, timeout=timeout)


def _check(cmd: Command, r, problems: list[str], *, figures=True):
    where = f"README.md:{cmd.line}: {cmd.text}"
    if r.returncode != 0:
        problems.append(f"{where}: exit {r.returncode}: {r.stderr.strip()[-800:]}")
    if "Traceback" in r.stderr:
        problems.append(f"{where}: Traceback on stderr: {r.stderr.strip()[-800:]}")
    if figures and cmd.comment:
        missing = _figures_missing(cmd.comment, r.stdout + r.stderr)
        if missing:
            problems.append(f"{where}: quotes {missing}, which it does not print")


def _serve(cmd: Command, cwd, problems):
    argv = list(cmd.argv)
    if "--port" in argv:
        argv[argv.index("--port") + 1] = "0"
    else:
        argv += ["--port", "0"]
    p = subprocess.Popen([sys.executable, "-m", "vsatctl", *argv], cwd=cwd, env=_env(),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        first = p.stderr.readline()
        m = re.search(r"listening on ([\d.]+):(\d+)", first)
        if not m:
            problems.append(f"README.md:{cmd.line}: serve printed {first!r}, not where it listens")
            return
        with socket.create_connection((m.group(1), int(m.group(2))), timeout=30) as s:
            s.sendall(b"P 120 40\np\n")
            reply = b""
            deadline = time.monotonic() + 30
            while reply.count(b"\n") < 3 and time.monotonic() < deadline:
                reply += s.recv(1024)
        if not reply.startswith(b"RPRT 0\n"):
            problems.append(f"README.md:{cmd.line}: serve answered {reply!r} to P 120 40")
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
        r = subprocess.CompletedProcess(p.args, p.returncode, out, first + err)
        _check(cmd, r, problems, figures=False)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def _start_pty(cmd: Command, cwd, problems):
    p = subprocess.Popen([sys.executable, "-m", "vsatctl", *cmd.argv], cwd=cwd, env=_env(),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = p.stdout.readline().strip()
    if not first.startswith("/dev/"):
        p.kill()
        _out, err = p.communicate()
        problems.append(f"README.md:{cmd.line}: firmware run printed {first!r}: {err[-800:]}")
        return None, None
    return p, first


def _stop_pty(cmd: Command, p, problems):
    p.send_signal(signal.SIGINT)
    try:
        out, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
    r = subprocess.CompletedProcess(p.args, p.returncode, out, err)
    _check(cmd, r, problems, figures=False)


def run_block(block: Block, tmp: pathlib.Path, avr_missing: str | None, own: bool = False):
    """Run one block in its own folder: (ran, skipped {text: reason}, problems, seconds)."""
    t0 = time.perf_counter()
    cwd = tmp / f"block{block.line}"
    shutil.copytree(ROOT / "examples", cwd / "examples")
    ran, skipped, problems = [], {}, []
    if block.lang == "python":
        r = subprocess.run([sys.executable, "-c", block.code], cwd=cwd, env=_env(),
                           capture_output=True, text=True, timeout=TIMEOUT_S)
        if r.returncode != 0 or "Traceback" in r.stderr:
            problems.append(f"README.md:{block.line}: python block: {r.stderr.strip()[-800:]}")
        ran.append(f"python block at line {block.line}")
        return ran, skipped, problems, time.perf_counter() - t0
    pty = None
    try:
        for cmd in block.commands:
            if avr_missing and _needs_avr(cmd.argv):
                skipped[cmd.text] = f"needs the AVR toolchain/simavr: {avr_missing}"
                continue
            broken = _known_broken(cmd.argv)
            if broken:
                r = _run(cmd.argv, cwd)
                if r.returncode == 0 and "Traceback" not in r.stderr:
                    problems.append(f"README.md:{cmd.line}: {cmd.text} runs now: take it off "
                                    "KNOWN_BROKEN")
                skipped[cmd.text] = f"known broken: {broken}"
                continue
            special = _special(cmd.argv)
            if special and special[0] == "own" and not own:
                skipped[cmd.text] = f"in its own test: {special[1]}"
                continue
            if special and special[0] == "help":
                _check(cmd, _run([*cmd.argv[:1], "--help"], cwd), problems, figures=False)
                skipped[cmd.text] = f"--help only: {special[1]}"
                continue
            if special and special[0] == "serve":
                _serve(cmd, cwd, problems)
                ran.append(cmd.text)
                continue
            if special and special[0] == "pty":
                p, path = _start_pty(cmd, cwd, problems)
                if p is not None:
                    pty = (cmd, p, path)
                ran.append(cmd.text)
                continue
            argv = cmd.argv
            if PTY_PLACEHOLDER in argv:
                if pty is None:
                    skipped[cmd.text] = "its emulated controller did not start (reported above)"
                    continue
                argv = [pty[2] if a == PTY_PLACEHOLDER else a for a in argv]
            _check(cmd, _run(argv, cwd), problems)
            ran.append(cmd.text)
    finally:
        if pty is not None:
            _stop_pty(pty[0], pty[1], problems)
    return ran, skipped, problems, time.perf_counter() - t0


def test_quick_start_is_the_two_commands():
    _blocks, quick = parse_readme(README.read_text())
    assert len(quick) == 2, quick
    install, tests = quick
    assert install.startswith("python3 -m venv .venv && .venv/bin/pip install")
    assert " . " in f"{install} " and install.endswith(".venv/bin/vsatctl report --out report")
    assert tests == "./test.sh"


def test_the_parser_finds_commands_continuations_and_comments():
    text = (
        "## A\n\n```bash\nvsatctl a --x 1   # 2.5 s\n$ vsatctl b \\\n    --y 'q # r'\n"
        "rotctl -m 2 p\n```\n"
    )
    (block,), quick = parse_readme(text)
    assert quick == []
    assert [c.argv for c in block.commands] == [["a", "--x", "1"], ["b", "--y", "q # r"]]
    assert block.commands[0].comment == "2.5 s"
    assert _figures_missing("6.27 s, bound 5.992 s", "6.27 s | 5.992") == []
    assert _figures_missing("6.27 s", "6.28 s") == ["6.27"]
    assert _figures_missing("zeta 0.019873", "0.0198729952") == []


@pytest.mark.slow
def test_every_readme_command_runs(tmp_path):
    blocks, _quick = parse_readme(README.read_text())
    total = sum(len(b.commands) for b in blocks if b.lang != "python")
    total += sum(1 for b in blocks if b.lang == "python")
    assert total >= 16, "the README shows a worked example per command group"
    avr_missing = _avr_missing()
    order = blocks  # two blocks at a time (the machine has two cores)
    ran, skipped, problems, times = [], {}, [], []
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        for block, (r, s, p, sec) in zip(
            order, pool.map(lambda b: run_block(b, tmp_path, avr_missing), order), strict=True
        ):
            ran += r
            skipped.update(s)
            problems += p
            times.append((sec, block.line))
    print("README smoke: ran", len(ran), "skipped", len(skipped), "of", total)
    for text, reason in skipped.items():
        print(f"  skipped: {text}  ({reason})")
    for sec, line in sorted(times, reverse=True)[:5]:
        print(f"  block at line {line}: {sec:.1f} s")
    assert problems == [], "\n".join(problems)
    assert len(ran) + len(skipped) == total, "every README command is run or skipped with reason"
    assert all(reason for reason in skipped.values())


@pytest.mark.slow
def test_readme_report_runs(tmp_path):
    """The README's `vsatctl report` block (SPECIAL "own"), run as written."""
    blocks, _quick = parse_readme(README.read_text())
    mine = [b for b in blocks if any(_special(c.argv) == SPECIAL[("report",)]
                                     for c in b.commands)]
    assert mine, "the README shows vsatctl report"
    for block in mine:
        ran, _skipped, problems, _sec = run_block(block, tmp_path, None, own=True)
        assert problems == [], "\n".join(problems)
        assert any(t.startswith("vsatctl report") for t in ran)
