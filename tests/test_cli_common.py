"""The shared CLI helpers of vsatctl.cli.common: option groups, spec options, metric rows."""

from __future__ import annotations

import inspect
from types import SimpleNamespace
from typing import Annotated

import pytest
import typer
from typer.testing import CliRunner

from vsatctl.cli import common as cm
from vsatctl.errors import ConfigError

A = Annotated[int, typer.Option("--a", help="A.")]
B = Annotated[str, typer.Option("--b", help="B.")]


def test_option_group_replaces_the_parameter_in_place_and_packs_the_values():
    seen = {}

    @cm.option_group("grp", [("a", A, 1), ("b", B, "x")], pack=SimpleNamespace)
    def cmd(first: Annotated[int, typer.Option("--first")] = 0, grp=None, last: bool = False):
        seen.update(first=first, grp=grp, last=last)

    names = list(inspect.signature(cmd).parameters)
    assert names == ["first", "a", "b", "last"]
    assert all(
        p.kind is inspect.Parameter.KEYWORD_ONLY for p in inspect.signature(cmd).parameters.values()
    )
    cmd(first=3, a=5, b="y", last=True)
    assert seen == {"first": 3, "grp": SimpleNamespace(a=5, b="y"), "last": True}


def test_option_group_is_read_by_typer_in_order():
    app = typer.Typer()
    got = {}

    @app.command()
    @cm.option_group("grp", [("a", A, 1), ("b", B, "x")])
    def cmd(grp=None):
        got.update(grp)

    r = CliRunner().invoke(app, ["--b", "z"])
    assert r.exit_code == 0, r.output
    assert got == {"a": 1, "b": "z"}
    help_text = CliRunner().invoke(app, ["--help"]).output
    assert help_text.index("--a") < help_text.index("--b")


def test_option_group_needs_the_parameter():
    with pytest.raises(TypeError, match="grp"):
        cm.option_group("grp", [("a", A, 1)])(lambda other=None: None)


def test_groups_stack():
    @cm.option_group("g1", [("a", A, 1)])
    @cm.option_group("g2", [("b", B, "x")])
    def cmd(g1=None, g2=None):
        return g1, g2

    assert list(inspect.signature(cmd).parameters) == ["a", "b"]
    assert cmd(a=2, b="y") == ({"a": 2}, {"b": "y"})


def test_spec_options_give_the_fields_of_the_options_given():
    @cm.spec_options({"max_u": ("max_peak_u_bits", "Peak."), "max_sse": ("max_abs", "SSE.")})
    def cmd(specs=None):
        return specs

    params = inspect.signature(cmd).parameters
    assert list(params) == ["max_u", "max_sse"]
    assert params["max_u"].default is None
    assert cmd(max_u=200.0, max_sse=None) == {"max_peak_u_bits": 200.0}


def test_metric_rows_take_the_shared_labels_or_the_given_row():
    rows = cm.metric_rows("overshoot_pct", ("x", "label x", "u"))
    assert rows == (("overshoot_pct", "overshoot", "%"), ("x", "label x", "u"))


def test_parse_floats_one_message_for_a_bad_number_or_count():
    assert cm.parse_floats("--p", " 1, 2.5", (2,)) == [1.0, 2.5]
    for text in ("1,x", "1,2,3"):
        with pytest.raises(ConfigError, match="--p must be 2 comma-separated numbers"):
            cm.parse_floats("--p", text, (2,))
    with pytest.raises(ConfigError, match="finite"):
        cm.parse_floats("--p", "1,nan", (2,))


def test_write_profile_option_without_the_option_writes_nothing():
    assert cm.write_profile_option(SimpleNamespace(write_profile=None), {}, "note") is None
