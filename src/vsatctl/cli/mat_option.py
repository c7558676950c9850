"""The ``--mat PATH`` option (MATLAB .mat export beside --csv) shared by simulate, montecarlo and
identify: checked when parsed, written with :func:`vsatctl.export.write_mat`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from ..errors import ConfigError
from .common import check_out_path


def _check_mat(path: Path | None) -> Path | None:
    if path is not None:
        if path.suffix.lower() != ".mat":
            raise ConfigError(f"--mat {path}: the file name must end in .mat")
        check_out_path(path, "--mat")
    return path


MatOpt = Annotated[
    Path | None,
    typer.Option(
        "--mat",
        help="Also write the results as a MATLAB .mat file (load it in MATLAB or Octave).",
        callback=_check_mat,
    ),
]


def write_mat_option(path: Path | None, data: Any) -> Path | None:
    """Write ``data`` (a result with ``to_dict()``, a SimResult, a list of them, or a mapping)."""
    if path is None:
        return None
    from ..export import mat_data, write_mat

    return write_mat(path, mat_data(data))
