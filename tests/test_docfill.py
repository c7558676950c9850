"""``vsatctl._docfill.DocFragments``: shared numpydoc fragments put into docstrings."""

from __future__ import annotations

import inspect

import pytest

from vsatctl._docfill import DocFragments

_DOC = DocFragments(
    x="""
    x : float
        The input.""",
    raises="""
    ValueError
        Never.""",
)


def test_fills_whole_placeholder_lines_at_their_indent():
    @_DOC
    def f(x, limits):
        """Sum.

        Parameters
        ----------
        {x}
        limits : {"a", "b"}
            Braces that are not a whole line stay.

        Raises
        ------
        {raises}
        """

    doc = inspect.getdoc(f)
    assert 'x : float\n    The input.\nlimits : {"a", "b"}' in doc
    assert doc.endswith("Raises\n------\nValueError\n    Never.")


def test_a_class_and_its_methods():
    @_DOC
    class C:
        """C.

        Parameters
        ----------
        {x}
        """

        def m(self, x):
            """M.

            Parameters
            ----------
            {x}
            """

    assert "{x}" not in C.__doc__ and "{x}" not in C.m.__doc__
    assert inspect.getdoc(C.m).endswith("x : float\n    The input.")


def test_an_unknown_fragment_fails_at_import():
    with pytest.raises(KeyError):
        DocFragments().fill("A.\n\n    {nothing}\n")
