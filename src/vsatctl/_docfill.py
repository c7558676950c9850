"""Shared numpydoc fragments (no vsatctl imports: every layer may use it).

An argument documented the same way in many places is written once, in a :class:`DocFragments`,
and each docstring names it on a line of its own, ``{name}``.  Decorating the function (or the
class: its docstring and its methods') puts the fragment in, indented like that line, so
``__doc__`` -- what ``help()``, :func:`inspect.getdoc` and the docstring tests read -- is the
complete numpydoc text.  Only whole ``{name}`` lines are replaced: braces elsewhere
(``limits : {"operating", "mechanical"}``) stay.

>>> import inspect
>>> doc = DocFragments(x="x : float\\n    The input.")
>>> @doc
... def f(x):
...     '''Identity.
...
...     Parameters
...     ----------
...     {x}
...     '''
...     return x
>>> print(inspect.getdoc(f))
Identity.
<BLANKLINE>
Parameters
----------
x : float
    The input.
"""

from __future__ import annotations

import inspect
import re
import textwrap
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T", bound=Callable)

_PLACEHOLDER = re.compile(r"^(?P<indent>[ \t]*)\{(?P<name>[A-Za-z_][A-Za-z0-9_]*)\}[ \t]*$", re.M)


class DocFragments:
    """Named numpydoc fragments, and the decorator that puts them into docstrings.

    Parameters
    ----------
    **fragments : str
        Fragment name -> its text, dedented as a whole (a parameter entry: ``name : type``,
        then its description indented under it).
    """

    def __init__(self, **fragments: str):
        self.fragments = {k: textwrap.dedent(v).strip("\n") for k, v in fragments.items()}

    def fill(self, doc: str) -> str:
        """``doc`` with each ``{name}`` line replaced by that fragment, indented like the line.

        Parameters
        ----------
        doc : str
            A docstring.

        Returns
        -------
        str

        Raises
        ------
        KeyError
            A ``{name}`` line names no fragment.
        """

        def put(m: re.Match) -> str:
            text = self.fragments[m["name"]]
            return "\n".join(m["indent"] + line if line else "" for line in text.splitlines())

        return _PLACEHOLDER.sub(put, doc)

    def __call__(self, obj: T) -> T:
        """Fill the docstring of a function, or of a class and each of its functions, in place.

        Parameters
        ----------
        obj : callable or type
            The function or method, or a class (its own docstring and its methods' are filled).

        Returns
        -------
        callable or type
            ``obj`` itself.
        """
        targets = [obj]
        if isinstance(obj, type):
            targets += [f for f in vars(obj).values() if inspect.isfunction(f)]
        for t in targets:
            if t.__doc__:
                t.__doc__ = self.fill(t.__doc__)
        return obj
