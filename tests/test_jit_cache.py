"""numba's cache is keyed by the package's sources (vsatctl._jit): a compiled block inlines
the schema's column indices from another module, so an edit there must not load stale code."""

from __future__ import annotations

import os
import subprocess
import sys
import time

from vsatctl import _jit


def test_the_cache_directory_is_named_by_the_sources(tmp_path):
    stale = tmp_path / "vsatctl" / "numba" / "0123456789abcdef"
    stale.mkdir(parents=True)
    (stale / "old.nbi").write_bytes(b"x")
    old = time.time() - _jit.STALE_CACHE_S - 60
    os.utime(stale, (old, old))
    fresh = tmp_path / "vsatctl" / "numba" / "fedcba9876543210"
    fresh.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    out = subprocess.run(
        [sys.executable, "-c", "import numba, vsatctl._jit as j; "
         "print(numba.config.CACHE_DIR); print(j.source_stamp())"],
        env=env, capture_output=True, text=True, check=True,
    ).stdout.split()  # fmt: skip
    assert out[0] == str(tmp_path / "vsatctl" / "numba" / out[1])
    assert not stale.exists() and fresh.exists()  # only the long-unused one is removed


def test_the_stamp_changes_with_any_source(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "_jit.py").write_text("")
    (pkg / "schema.py").write_text("A = 1\n")
    monkeypatch.setattr(_jit, "__file__", str(pkg / "_jit.py"))
    a = _jit.source_stamp()
    (pkg / "schema.py").write_text("A = 2\n")
    assert _jit.source_stamp() != a
