"""A small catalogue of geostationary satellites, bundled and user-extendable (issue 6).

The bundled list (``vsatctl/satellites.toml``) holds well-known satellites at their nominal
orbital slots.  Satellites move, retire and are replaced: check the slot with the operator
before an installation.  A user catalogue has the same format and is merged over the bundled
one (an entry with the same name replaces it)::

    [[satellite]]
    name = "My Sat 1"
    longitude_deg = -97.0            # east positive (97 W)
    polarisation_offset_deg = 0.0    # optional, added to the geometric skew
    note = "free text"               # optional

Names are matched ignoring case, accents, spaces, hyphens and underscores ("astra1kr" finds
"Astra 1KR", "turksat 4a" finds "Türksat 4A").
"""

from __future__ import annotations

import difflib
import math
import tomllib
import unicodedata
from collections.abc import Iterator, Mapping
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path

from ..errors import ConfigError
from ..fileio import read_toml
from .geometry import wrap_longitude_deg

BUILTIN_CATALOG = "satellites.toml"
_FIELDS = {"name", "longitude_deg", "polarisation_offset_deg", "note"}


def _key(name: str) -> str:
    """Match key: case, accents, spaces, hyphens and underscores ignored."""
    decomposed = unicodedata.normalize("NFKD", name.casefold())
    return "".join(ch for ch in decomposed if ch not in " -_" and not unicodedata.combining(ch))


def slot_text(longitude_deg: float) -> str:
    """An orbital longitude as installers write it: ``19.2E``, ``101W``, ``0``, ``180``."""
    lon = float(wrap_longitude_deg(longitude_deg))
    if lon in (0.0, 180.0):
        return f"{lon:g}"
    return f"{abs(lon):g}{'E' if lon > 0 else 'W'}"


@dataclass(frozen=True)
class Satellite:
    """One geostationary satellite.

    Parameters
    ----------
    name : str
        Its name (non-empty); catalogues match it ignoring case, accents, spaces, hyphens
        and underscores.
    longitude_deg : float
        Nominal orbital longitude [deg], east positive; stored wrapped to (-180, 180].
    polarisation_offset_deg : float, optional
        Added to the geometric skew [deg] (-90..90; default 0: polarisation referenced to the
        satellite's north-south axis).
    note : str, optional
        Free text.

    Raises
    ------
    ConfigError
        An empty name, or a longitude or offset that is not a number or out of range.
    """

    name: str
    longitude_deg: float
    polarisation_offset_deg: float = 0.0
    note: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ConfigError(f"satellite name must be a non-empty string, got {self.name!r}")
        for fld, low, high in (
            ("longitude_deg", -math.inf, math.inf),
            ("polarisation_offset_deg", -90.0, 90.0),
        ):
            v = getattr(self, fld)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ConfigError(f"satellite {self.name!r}: {fld} must be a number, got {v!r}")
            if not low <= v <= high:
                raise ConfigError(
                    f"satellite {self.name!r}: {fld} must be within {low:g}..{high:g} deg, "
                    f"got {v:g}"
                )
        object.__setattr__(self, "longitude_deg", float(wrap_longitude_deg(self.longitude_deg)))
        object.__setattr__(self, "polarisation_offset_deg", float(self.polarisation_offset_deg))

    @property
    def slot(self) -> str:
        """The orbital slot as installers write it (:func:`slot_text`)."""
        return slot_text(self.longitude_deg)

    def to_dict(self) -> dict:
        """JSON-ready: the fields.

        Returns
        -------
        dict
        """
        return asdict(self)


class SatelliteCatalog(Mapping[str, Satellite]):
    """Satellites by name, iterated west to east.  Immutable; build variants with
    :meth:`merged`."""

    def __init__(self, satellites: Mapping[str, Satellite] | list[Satellite] = ()):
        sats = list(satellites.values()) if isinstance(satellites, Mapping) else list(satellites)
        self._by_key: dict[str, Satellite] = {}
        for s in sats:
            self._by_key[_key(s.name)] = s

    def __getitem__(self, name: str) -> Satellite:
        try:
            return self._by_key[_key(name)]
        except KeyError:
            raise KeyError(name) from None

    def __iter__(self) -> Iterator[str]:
        return iter(s.name for s in self.satellites())

    def __len__(self) -> int:
        return len(self._by_key)

    def satellites(self) -> list[Satellite]:
        """Every satellite, west to east (by longitude, then name)."""
        return sorted(self._by_key.values(), key=lambda s: (s.longitude_deg, s.name))

    def lookup(self, name: str) -> Satellite:
        """The satellite called ``name``.

        Raises
        ------
        ConfigError
            No such satellite; the message suggests close names.
        """
        if not isinstance(name, str) or not name.strip():
            raise ConfigError(f"satellite name must be a non-empty string, got {name!r}")
        try:
            return self[name]
        except KeyError:
            pass
        names = {_key(s.name): s.name for s in self._by_key.values()}
        close = difflib.get_close_matches(_key(name), list(names), n=3, cutoff=0.6)
        hint = f"; did you mean {', '.join(repr(names[c]) for c in close)}?" if close else ""
        raise ConfigError(
            f"unknown satellite {name!r}{hint} (the catalogue has {len(self)}: list them with "
            "'vsatctl point --site LAT,LON --all', add one with --catalog FILE.toml)"
        ) from None

    def merged(self, other: SatelliteCatalog) -> SatelliteCatalog:
        """A catalogue with ``other``'s entries added, replacing same-named ones."""
        return SatelliteCatalog([*self._by_key.values(), *other._by_key.values()])

    def __repr__(self) -> str:
        return f"<SatelliteCatalog {len(self)} satellites>"


def catalog_from_dict(data: Mapping, *, source: str = "<dict>") -> SatelliteCatalog:
    """Validate a catalogue read from TOML (``{"satellite": [{...}, ...]}``)."""
    extra = set(data) - {"satellite"}
    if extra:
        raise ConfigError(
            f"catalogue {source}: unknown key {sorted(extra)[0]!r} (expected [[satellite]] tables)"
        )
    entries = data.get("satellite", [])
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise ConfigError(f"catalogue {source}: 'satellite' must be an array of [[satellite]]")
    sats: list[Satellite] = []
    seen: dict[str, str] = {}
    for i, e in enumerate(entries, start=1):
        where = f"catalogue {source}: satellite #{i}"
        unknown = set(e) - _FIELDS
        if unknown:
            raise ConfigError(
                f"{where}: unknown field {sorted(unknown)[0]!r} "
                f"(fields: {', '.join(sorted(_FIELDS))})"
            )
        for req in ("name", "longitude_deg"):
            if req not in e:
                raise ConfigError(f"{where}: missing field {req!r}")
        note = e.get("note", "")
        if not isinstance(note, str):
            raise ConfigError(f"{where}: note must be a string, got {note!r}")
        try:
            sat = Satellite(
                name=e["name"],
                longitude_deg=e["longitude_deg"],
                polarisation_offset_deg=e.get("polarisation_offset_deg", 0.0),
                note=note,
            )
        except ConfigError as err:
            raise ConfigError(f"catalogue {source}: {err}") from None
        k = _key(sat.name)
        if k in seen:
            raise ConfigError(f"{where}: duplicate name {sat.name!r} (also {seen[k]!r})")
        seen[k] = sat.name
        sats.append(sat)
    return SatelliteCatalog(sats)


def builtin_catalog() -> SatelliteCatalog:
    """The bundled catalogue."""
    text = resources.files("vsatctl").joinpath(BUILTIN_CATALOG).read_text("utf-8")
    return catalog_from_dict(tomllib.loads(text), source="(built-in)")


def load_catalog(*paths: str | Path) -> SatelliteCatalog:
    """The bundled satellite catalogue with each user catalogue file merged over it, in order
    (an entry with the same name replaces the earlier one).

    Parameters
    ----------
    *paths : str or Path
        User catalogue TOML files (``[[satellite]]`` entries with ``name``,
        ``longitude_deg`` [deg, east positive], optional ``polarisation_offset_deg`` [deg] and
        ``note``).  None: the bundled catalogue alone.

    Returns
    -------
    SatelliteCatalog
        A read-only mapping name -> :class:`Satellite`, iterated west to east.

    Raises
    ------
    ConfigError
        A file is missing, not TOML, or has a bad entry (named by its position and field).
    """
    cat = builtin_catalog()
    for path in paths:
        p = Path(path)
        data = read_toml(p, "catalogue")
        cat = cat.merged(catalog_from_dict(data, source=str(p)))
    return cat
