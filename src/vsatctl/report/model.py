"""The report's content model: sections of text, tables and figures (no rendering here)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..jsonable import to_jsonable


@dataclass
class Table:
    title: str
    columns: list[str]
    rows: list[list[Any]]
    note: str = ""

    def to_dict(self) -> dict:
        return {
            "title": self.title,
            "columns": self.columns,
            "rows": [[to_jsonable(v) for v in r] for r in self.rows],
            "note": self.note,
        }


@dataclass
class Figure:
    name: str  # file stem, unique in the report
    caption: str
    fig: Any = None  # matplotlib figure until written
    path: str = ""  # relative path once written


@dataclass
class Section:
    key: str
    title: str
    text: list[str] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    data: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "title": self.title,
            "text": self.text,
            "tables": [t.to_dict() for t in self.tables],
            "figures": [
                {"name": f.name, "caption": f.caption, "path": f.path} for f in self.figures
            ],
            "data": to_jsonable(self.data),
        }
