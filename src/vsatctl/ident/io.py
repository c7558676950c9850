"""Logged data in and out: CSV logs with a header row (SPEC section 9).

A log is a CSV file whose first non-comment line names the columns, for example::

    time_s,position_bits,u_bits
    0.00,2597,0
    0.01,2597,150

Lines starting with ``#`` and blank lines are skipped.  Only the columns a caller asks for
are parsed and checked, so a log may carry extra (even non-numeric) columns.  Every problem
is a :class:`~vsatctl.errors.DataError` naming the file, the line and the column.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError, DataError
from ..fileio import atomic_output, check_regular_file
from .io_lines import BLOCK_BYTES, CHUNK_BYTES, Columns, FilteredReader, Progress

TIME_COL = "time_s"

#: Fewest samples any identification accepts.
MIN_SAMPLES = 10


@dataclass(frozen=True)
class LogData:
    """One log: a strictly increasing time axis and named numeric columns.

    ``line(i)`` is the file line of sample ``i`` (1-based, the header included), so later
    checks can point at the line of a problem: ``first_line + i`` when the rows follow each
    other, ``line_numbers[i]`` when comments or blank lines sit between them.  Synthetic logs
    number their lines as the CSV :func:`write_log` would write them.
    """

    source: str
    time_s: np.ndarray
    columns: Mapping[str, np.ndarray] = field(default_factory=dict)
    line_numbers: np.ndarray | None = None
    first_line: int = 2

    def __post_init__(self):
        t = np.asarray(self.time_s, dtype=float)
        object.__setattr__(self, "time_s", t)
        object.__setattr__(
            self, "columns", {k: np.asarray(v, dtype=float) for k, v in self.columns.items()}
        )

    def __len__(self) -> int:
        return int(self.time_s.size)

    def has(self, name: str) -> bool:
        return name in self.columns

    def __getitem__(self, name: str) -> np.ndarray:
        if name == TIME_COL and name not in self.columns:
            return self.time_s
        if name not in self.columns:
            raise DataError(
                f"{self.source}: no column {name!r} (columns: {', '.join(self.columns) or 'none'})"
            )
        return self.columns[name]

    def line(self, index: int) -> int:
        """File line of sample ``index``."""
        if self.line_numbers is None:  # rows on consecutive lines (no comment among them)
            return self.first_line + int(index) % max(len(self), 1)
        return int(self.line_numbers[index])

    @property
    def dt_s(self) -> float:
        """Median sampling interval."""
        return float(np.median(np.diff(self.time_s))) if len(self) > 1 else float("nan")

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0]) if len(self) else 0.0

    def to_dict(self) -> dict:
        return {
            "source": self.source,
            "samples": len(self),
            "columns": list(self.columns),
            "dt_s": self.dt_s,
            "duration_s": self.duration_s,
        }

    def __repr__(self) -> str:
        return (
            f"<LogData {self.source} {len(self)} samples, dt={self.dt_s:g} s, "
            f"columns {', '.join(self.columns)}>"
        )


#: Longest line read [bytes]; a longer one (a file without line breaks) is refused.
MAX_LINE_BYTES = 1 << 20
#: Largest magnitude admitted in a data column (beyond it: an overflow marker, not a reading).
MAX_ABS_VALUE = 1e12
#: Largest time admitted after ``time_scale`` [s] (beyond it the time is not in seconds:
#: 1e10 s is 317 years, so POSIX timestamps in seconds still pass).
MAX_TIME_S = 1e10
#: Largest log read [bytes], checked before reading: about 16 million rows of three columns,
#: whose arrays stay well below 1 GB (a sparse or runaway file is refused at once).
MAX_LOG_BYTES = 256 << 20
#: Shortest time step admitted [s] after ``time_scale`` (a shorter one is not a sample
#: interval: 1e-300 s would divide by zero in every fit).
MIN_STEP_S = 1e-9



def _one_line(err: Exception, limit: int = 200) -> str:
    text = " ".join(str(err).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _header(fh, src: str) -> tuple[int, list[str], int]:
    """Skip ``#`` comments and blank lines; return (header line, names, byte offset after)."""
    ln, offset = 0, 0
    while True:
        raw = fh.readline(MAX_LINE_BYTES + 1)
        if raw == b"":
            raise DataError(
                f"{src}: empty file, expected a header row such as 'time_s,position_bits'"
            )
        ln += 1
        offset += len(raw)
        if len(raw) > MAX_LINE_BYTES:
            raise DataError(
                f"{src}: line {ln} is longer than {MAX_LINE_BYTES // 1024} KiB without a line "
                "break: not a CSV log"
            )
        try:
            text = raw.decode("utf-8-sig" if ln == 1 else "utf-8")
        except UnicodeDecodeError:
            raise DataError(f"{src}: line {ln} is not UTF-8 text: not a CSV log") from None
        if "\r" in text.rstrip("\r\n"):
            raise DataError(_bare_cr(src, ln))
        try:
            fields = next(csv.reader([text]), [])
        except csv.Error as err:  # a header cell beyond the csv module's 128 KiB field limit
            raise DataError(f"{src}: line {ln}: not a CSV header ({_one_line(err)})") from None
        if not fields or all(f.strip() == "" for f in fields) or fields[0].lstrip().startswith("#"):
            continue
        return ln, [h.strip() for h in fields], offset


def _bare_cr(src: str, line: int) -> str:
    return (
        f"{src}: line {line} holds a carriage return without a line feed (old Mac line "
        "endings?): a log's lines end with LF or CR LF; convert the file"
    )


def _skip_lines(fh, n: int) -> int:
    """Advance a binary file past ``n`` line breaks (counted in 16 MiB chunks); return the
    lines skipped (fewer at the end of the file)."""
    done = 0
    while done < n:
        pos = fh.tell()
        chunk = fh.read(16 << 20)
        if not chunk:
            break
        k = chunk.count(b"\n")
        if done + k < n:
            done += k
            continue
        cut = -1
        for _ in range(n - done):
            cut = chunk.index(b"\n", cut + 1)
        fh.seek(pos + cut + 1)
        done = n
    return done


def _diagnose(
    path: Path, src: str, header_line: int, header: list[str], use: list[str], from_line: int = 1
):
    """Find the first bad row the fast reader refused and raise its one-line message.

    Streams the file line by line (bounded lines) from ``from_line`` (the rows before it were
    read without a problem), parsing only the used columns.
    """
    idx = {name: header.index(name) for name in use}
    start = max(from_line, header_line + 1)
    with open(path, "rb") as fh:
        skipped = _skip_lines(fh, start - 1)
        lines = iter(lambda: fh.readline(MAX_LINE_BYTES + 1), b"")
        for ln, raw in enumerate(lines, start=skipped + 1):
            if ln <= header_line:
                continue
            if len(raw) > MAX_LINE_BYTES:
                raise DataError(
                    f"{src}: line {ln} is longer than {MAX_LINE_BYTES // 1024} KiB: a cell too "
                    "large for a log (or a missing line break)"
                )
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError:
                raise DataError(f"{src}: line {ln} is not UTF-8 text") from None
            try:
                fields = next(csv.reader([text]), [])
            except csv.Error as err:
                raise DataError(f"{src}: line {ln}: unreadable CSV ({err})") from None
            if not fields or all(f.strip() == "" for f in fields):
                continue
            if fields[0].lstrip().startswith("#"):
                continue
            if len(fields) != len(header):
                raise DataError(
                    f"{src}: line {ln} has {len(fields)} fields, the header on line "
                    f"{header_line} has {len(header)}"
                )
            for name, j in idx.items():
                v = fields[j]
                try:
                    x = float(v)
                except ValueError:
                    shown = "an empty cell" if v.strip() == "" else f"{v.strip()[:40]!r}"
                    raise DataError(
                        f"{src}: line {ln}, column {name!r}: {shown} is not a number"
                    ) from None
                if not np.isfinite(x):
                    raise DataError(
                        f"{src}: line {ln}, column {name!r}: {v.strip()!r} is not a finite "
                        "number (NaN and infinity are not admitted; drop or repair the row)"
                    )
    return None


def read_log(
    path: str | Path,
    columns: Sequence[str] = (),
    *,
    optional: Sequence[str] = (),
    time_col: str = TIME_COL,
    time_scale: float = 1.0,
    min_samples: int = MIN_SAMPLES,
    purpose: str = "identification",
    progress: Progress | None = None,
) -> LogData:
    """Read a CSV log and check the columns that will be used.

    The file is read in 16 MiB chunks parsed by pyarrow (multi-threaded, in 2 MiB blocks); only
    the used columns are converted, so memory is about 8 bytes per used cell: a 9-million-row
    log reads in about a second.  A row the fast reader refuses is then located by a
    line-by-line pass for the message.

    Parameters
    ----------
    path : str or Path
        The CSV file (header row first; ``#`` comment lines and blank lines skipped).  Only a
        regular file is read (not a device or FIFO); no line may exceed 1 MiB.
    columns : sequence of str
        Required data columns (besides the time column).
    optional : sequence of str
        Columns read and checked when present, silently absent otherwise.
    time_col : str
        Name of the time column; it must increase strictly.
    time_scale : float
        Seconds per unit of the time column (0.001 for a column in milliseconds).
    min_samples : int
        Fewest data rows admitted.
    purpose : str
        Named in the too-few-samples message (e.g. ``"openloop identification"``).
    progress : callable, optional
        ``progress(bytes_read, bytes_total)`` as the file is read.

    Returns
    -------
    LogData
        The time axis [s] and the requested columns as float arrays, keyed by column name.

    Raises
    ------
    DataError
        Missing, non-regular or unreadable file, no header, a missing column, a ragged row, a
        non-numeric, empty, NaN, infinite or absurdly large cell (beyond 1e12), non-increasing
        time or time beyond 1e10 s, or fewer than ``min_samples`` rows.  The message names the
        file, the line and the column.
    """
    p = Path(path)
    src = str(p)
    if not (
        isinstance(time_scale, int | float)
        and not isinstance(time_scale, bool)
        and np.isfinite(time_scale)
        and 1e-12 <= time_scale <= 1e6
    ):
        raise ConfigError(f"time_scale must be within 1e-12..1e6 s per unit, got {time_scale!r}")
    st = check_regular_file(p, "", DataError, expected="CSV log")
    if st.st_size > MAX_LOG_BYTES:
        raise DataError(
            f"{src}: {st.st_size / 2**20:.0f} MiB, larger than the {MAX_LOG_BYTES >> 20} MiB "
            "read for a log (about 16 million rows); cut it into shorter logs"
        )
    import pyarrow as pa
    from pyarrow import csv as pacsv

    try:
        fh = open(p, "rb")
    except OSError as err:
        raise DataError(f"{src}: cannot read ({err.strerror})") from None
    with fh:
        header_line, header, offset = _header(fh, src)
        use, names = _select_columns(src, header_line, header, [time_col, *columns], optional,
                                     time_col)  # fmt: skip

        reader = FilteredReader(fh, progress, st.st_size, offset, header_line)
        cols = Columns(use, st.st_size - offset)
        # each chunk of whole lines parsed from memory: no Python file object, callback or
        # buffer is handed to pyarrow, whose threads would call back into Python (one doing so
        # as the interpreter exits aborts it: "terminate called without an active exception")
        read_options = pacsv.ReadOptions(
            column_names=names, block_size=BLOCK_BYTES, use_threads=False
        )  # one parsing thread: as fast on a small machine, and no pool left at exit
        parse_options = pacsv.ParseOptions(newlines_in_values=False)
        convert_options = pacsv.ConvertOptions(
            include_columns=use,
            column_types={n: pa.float64() for n in use},
            null_values=[""],
            strings_can_be_null=False,
        )
        try:
            while chunk := reader.chunk(CHUNK_BYTES):
                # copied into memory Arrow owns: a buffer over Python bytes would be released
                # on an Arrow thread, which must take the GIL, fatally if Python is exiting
                buf = pa.allocate_buffer(len(chunk))
                np.frombuffer(buf, dtype=np.uint8)[:] = np.frombuffer(chunk, dtype=np.uint8)
                table = pacsv.read_csv(
                    pa.BufferReader(buf), read_options=read_options,
                    parse_options=parse_options, convert_options=convert_options,
                )  # fmt: skip
                del chunk, buf
                for batch in table.to_batches():
                    if any(batch.column(j).null_count for j in range(len(use))):
                        raise pa.ArrowInvalid("empty cell")
                    cols.append(batch, reader.done - offset)
                table = batch = None  # no Arrow object outlives the read in this frame
        except (pa.ArrowException, csv.Error, UnicodeDecodeError) as err:
            _diagnose(p, src, header_line, header, use, header_line + 1 + cols.n)
            raise DataError(
                f"{src}: unreadable CSV after line {header_line} ({_one_line(err)})"
            ) from None
        except OSError as err:
            raise DataError(f"{src}: cannot read ({err.strerror or err})") from None
    if reader.bare_cr_line:
        raise DataError(_bare_cr(src, reader.bare_cr_line))
    n_rows = cols.n
    pa.default_memory_pool().release_unused()  # give the blocks back before the maths
    if n_rows < min_samples:
        raise DataError(f"{src}: {n_rows} data rows, {purpose} needs at least {min_samples}")
    parsed = cols.arrays()
    del cols
    first_line = header_line + 1
    lines = reader.line_numbers(first_line, n_rows)

    def line_of(i: int) -> int:
        return int(lines[i]) if lines is not None else first_line + int(i)

    for name in use:
        _check_cells(parsed[name], name, name == time_col, time_scale, src, line_of,
                     lambda line: _diagnose(p, src, header_line, header, use, line))  # fmt: skip
    t = parsed.pop(time_col)
    if time_scale != 1.0:
        t = t * float(time_scale)
    _check_increasing(t, src, time_col, line_of)
    return LogData(src, t, parsed, lines, first_line=first_line)


def _select_columns(src, header_line, header, wanted, optional, time_col):
    """The columns to read (the wanted ones, then the optional ones present) and the names to
    give every header column (unique; the used ones as they are)."""
    for name in wanted:
        if name not in header:
            hint = " (choose it with --time-col)" if name == time_col else ""
            raise DataError(
                f"{src}: no column {name!r} in the header on line {header_line} "
                f"(columns: {', '.join(header)}){hint}"
            )
    present_optional = [c for c in optional if c in header and c not in wanted]
    use = list(dict.fromkeys(wanted + present_optional))
    dup = [n for n in use if header.count(n) > 1]
    if dup:
        raise DataError(f"{src}: column {dup[0]!r} appears twice in the header")
    names = [h if h else f"_unnamed_{i}" for i, h in enumerate(header)]
    names = [n if names.count(n) == 1 else f"{n}_{i}" for i, n in enumerate(names)]
    names = [h if h in use else n for h, n in zip(header, names, strict=True)]
    return use, names


def _check_cells(arr, name, is_time, time_scale, src, line_of, diagnose) -> None:
    """Every cell of a column finite and within range (the time column: within MAX_TIME_S);
    ``diagnose(line)`` first looks for a malformed row there for the message."""
    bad = ~np.isfinite(arr)
    if np.any(bad):
        i = int(np.argmax(bad))
        diagnose(line_of(i))
        raise DataError(
            f"{src}: line {line_of(i)}, column {name!r}: {arr[i]} is not a finite number"
        )
    big = np.abs(arr) > (MAX_TIME_S / time_scale if is_time else MAX_ABS_VALUE)
    if np.any(big):
        i = int(np.argmax(big))
        if is_time:
            raise DataError(
                f"{src}: line {line_of(i)}, column {name!r}: time {arr[i] * time_scale:g} s "
                f"is beyond {MAX_TIME_S:g} s; is the column in seconds? (set the unit with "
                "--time-scale, e.g. 0.001 for milliseconds)"
            )
        raise DataError(
            f"{src}: line {line_of(i)}, column {name!r}: {arr[i]:g} is beyond "
            f"+-{MAX_ABS_VALUE:g} (a logger's overflow value?); drop or repair the row"
        )


def _check_increasing(t, src, time_col, line_of) -> None:
    """The time axis [s] increases strictly, by steps of at least :data:`MIN_STEP_S`."""
    d = np.diff(t)
    nonpos = d <= 0
    tiny = d < MIN_STEP_S
    if np.any(tiny) and not np.any(nonpos):
        i = int(np.argmax(tiny))
        raise DataError(
            f"{src}: line {line_of(i + 1)}, column {time_col!r}: a time step of {d[i]:.3g} s "
            f"after line {line_of(i)}, below {MIN_STEP_S:g} s; is the column in seconds? (set "
            "the unit with --time-scale, e.g. 0.001 for milliseconds)"
        )
    del d, tiny
    if np.any(nonpos):
        i = int(np.argmax(nonpos))
        raise DataError(
            f"{src}: line {line_of(i + 1)}, column {time_col!r}: time {t[i + 1]:g} s does not "
            f"increase after {t[i]:g} s on line {line_of(i)} (the time column must increase "
            "strictly; sort the log or remove duplicate rows)"
        )


def write_log(path: str | Path, log: LogData, *, time_col: str = TIME_COL) -> Path:
    """Write a log as CSV (header ``time_s,<columns...>``); integers stay integers."""
    p = Path(path)
    names = list(log.columns)
    cols = [log.time_s, *(log.columns[n] for n in names)]
    with atomic_output(p, newline="") as fh:
        w = csv.writer(fh)
        w.writerow([time_col, *names])
        for row in zip(*cols, strict=True):
            w.writerow([f"{v:.15g}" for v in row])
    return p


def uniform_samples(time_s, x, *, source: str = "", rel_jitter: float = 0.01):
    """Return ``(t, x, dt_s)`` on a uniform time grid, as the FFT needs.

    A log whose sampling interval varies by at most ``rel_jitter`` (1 %) of its median is used
    as it is.  A jittery log is linearly resampled (as many samples, at the mean interval).
    A gap longer than three intervals is an error (resampling would invent data).
    """
    t = np.asarray(time_s, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.size < 4:
        raise DataError(f"{source}: {t.size} samples, need at least 4 for a spectrum")
    d = np.diff(t)
    dt = float(np.median(d))
    d_max, d_min = float(d.max()), float(d.min())  # no temporaries: logs have millions of rows
    if d_max > 3 * dt:
        i = int(np.argmax(d > 3 * dt))
        raise DataError(
            f"{source}: a gap of {d[i]:g} s after t = {t[i]:g} s (sample {i + 1}) in a log "
            f"sampled every {dt:g} s; split the log or fill the gap"
        )
    del d
    if max(d_max - dt, dt - d_min) <= rel_jitter * dt:
        return t, x, dt
    dt = float((t[-1] - t[0]) / (t.size - 1))  # the mean interval: jitter averages out
    tu = t[0] + dt * np.arange(t.size)
    return tu, np.interp(tu, t, x), dt
