"""The log reader's pieces between the file and pyarrow (:func:`vsatctl.ident.io.read_log`):
the body in chunks of whole lines without its comment and blank lines, and the float columns
grown batch by batch."""

from __future__ import annotations

from array import array
from collections.abc import Callable

import numpy as np

Progress = Callable[[int, int], None]

#: pyarrow's block; larger than a line, small for memory [bytes]
BLOCK_BYTES = 2 << 20
#: the lines handed to pyarrow at once (parsed in 2 MiB blocks) [bytes]
CHUNK_BYTES = 16 << 20


#: a chunk holding any of these may hold a comment or blank line: it is filtered line by line
_MARKERS = (b"#", b"\n\n", b"\n\r\n", b"\n ", b"\n\t", b"\n,", b"\n\r")
#: the bytes bytes.strip() removes (ASCII whitespace)
_SPACE = np.frombuffer(b" \t\n\r\x0b\x0c", dtype=np.uint8)


class FilteredReader:
    """The log's body in chunks of whole lines for pyarrow, without its comment and blank
    lines (read here, on the calling thread: pyarrow never calls back into Python).

    Chunks are cut at line breaks; a chunk with no sign of a comment or blank line (the
    usual case: a ``bytes.find`` per marker) passes untouched, any other is filtered line by
    line.  The file line of every removed line is kept, so data row ``i`` can be traced back
    to its line.  Bytes read are reported to ``progress``.
    """

    def __init__(self, fh, progress: Progress | None, total: int, start: int, line: int):
        self.fh, self.progress, self.total = fh, progress, total
        self.done = start
        self.line = line  # file lines consumed so far (the header's)
        # the removed lines as runs (first line, count): 50 MB of blank lines is one run
        self.run_start: array[int] = array("q")
        self.run_len: array[int] = array("q")
        self._tail = b""
        self._out = bytearray()
        self._eof = False
        self.bare_cr_line = 0  # > 0: a carriage return without a line feed, near this line

    def _removed(self, lines: np.ndarray) -> None:
        """Record the (increasing) file lines ``lines`` as removed, merged into runs."""
        if lines.size == 0:
            return
        cut = np.flatnonzero(np.diff(lines) != 1) + 1
        starts = lines[np.r_[0, cut]]
        lens = np.diff(np.r_[0, cut, lines.size])
        if self.run_start and self.run_start[-1] + self.run_len[-1] == starts[0]:
            self.run_len[-1] += int(lens[0])
            starts, lens = starts[1:], lens[1:]
        self.run_start.extend(starts.tolist())
        self.run_len.extend(lens.tolist())

    def _filter(self, data: bytes) -> bytes:
        if not any(m in data for m in _MARKERS) and not data.startswith((b"\n", b"\r", b" ")):
            self.line += data.count(b"\n")
            return data
        if not data.endswith(b"\n"):
            data += b"\n"  # the last line of a file without a final line break
        # vectorised (a chunk may hold a million blank lines): a line is dropped when its
        # first non-space byte is '#' or it holds nothing but spaces and commas
        a = np.frombuffer(data, dtype=np.uint8)
        ends = np.flatnonzero(a == 10)
        starts = np.r_[0, ends[:-1] + 1]
        space = np.isin(a, _SPACE)
        solid = np.flatnonzero(~space)
        first = np.searchsorted(solid, starts)
        has_solid = first < np.searchsorted(solid, ends)
        first_byte = a[solid[np.minimum(first, max(solid.size - 1, 0))]] if solid.size else a[:0]
        comment = has_solid & (first_byte == ord("#")) if solid.size else has_solid
        real = np.flatnonzero(~(space | (a == ord(","))))
        has_real = np.searchsorted(real, starts) < np.searchsorted(real, ends)
        drop = comment | ~has_real
        self._removed(self.line + 1 + np.flatnonzero(drop))
        self.line += int(ends.size)
        if not drop.any():
            return data
        keep_byte = np.repeat(~drop, np.diff(np.r_[0, ends + 1]))
        return a[keep_byte].tobytes()

    def _fill(self, n: int) -> None:
        while len(self._out) < n and not self._eof:
            data = self.fh.read(BLOCK_BYTES)
            if data and data.count(b"\r") != data.count(b"\r\n"):
                # a bare CR (old Mac line endings): pyarrow would cut lines the line count
                # does not see; end the stream here and let read_log refuse the file
                self.bare_cr_line = self.line + self._tail.count(b"\n") + 1
                data = b""
            if data:
                self.done += len(data)
                if self.progress is not None:
                    self.progress(self.done, self.total)
                data = self._tail + data
                cut = data.rfind(b"\n") + 1
                self._tail = data[cut:]
                self._out += self._filter(data[:cut])
            else:
                self._eof = True
                if self._tail:
                    self._out += self._filter(self._tail)
                    self._tail = b""

    def chunk(self, n: int) -> bytes:
        """The next whole lines of the body, at least ``n`` bytes of them unless at the end
        (b"" at the end)."""
        self._fill(n)
        data = bytes(self._out)
        self._out.clear()
        return data

    def line_numbers(self, first_line: int, n_rows: int) -> np.ndarray | None:
        """The file line of every data row, or None when they follow each other."""
        if not self.run_start:
            return None
        starts = np.frombuffer(self.run_start, dtype=np.int64)
        lens = np.frombuffer(self.run_len, dtype=np.int64)
        before = np.r_[0, np.cumsum(lens)[:-1]]  # lines removed before each run
        at_row = starts - first_line - before  # the data row each run comes before
        shift = np.zeros(n_rows + 1, dtype=np.int64)
        ok = at_row <= n_rows
        np.add.at(shift, at_row[ok], lens[ok])
        return first_line + np.arange(n_rows, dtype=np.int64) + np.cumsum(shift)[:n_rows]


class Columns:
    """Float columns filled batch by batch into arrays grown geometrically (no list of
    chunks to concatenate: the peak is the columns plus one batch)."""

    def __init__(self, names: list[str], body_bytes: int):
        self.names, self.body_bytes, self.n = names, max(body_bytes, 1), 0
        self.data = {n: np.empty(1024) for n in names}

    def append(self, batch, bytes_done: int) -> None:
        k = batch.num_rows
        need = self.n + k
        cap = next(iter(self.data.values())).size
        if need > cap:
            # estimate the whole file's rows from the bytes per row so far (+ 5 %)
            guess = int(need * self.body_bytes / max(bytes_done, 1) * 1.05) + 1024
            new = max(need, guess, int(cap * 1.5))
            for n in self.names:
                grown = np.empty(new)
                grown[: self.n] = self.data[n][: self.n]
                self.data[n] = grown
        for j, n in enumerate(self.names):
            self.data[n][self.n : need] = batch.column(j).to_numpy(zero_copy_only=False)
        self.n = need

    def arrays(self) -> dict[str, np.ndarray]:
        out = {}
        for n in self.names:
            a = self.data.pop(n)
            # shrink in place when the estimate overshot (no copy of the kept part)
            out[n] = a[: self.n].copy() if a.size > 1.2 * self.n + 1024 else a[: self.n]
        return out


__all__ = ["BLOCK_BYTES", "CHUNK_BYTES", "Columns", "FilteredReader"]
