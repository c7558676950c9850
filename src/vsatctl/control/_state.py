"""Named views of the numpy state arrays the compiled kernels step in place."""

from __future__ import annotations


def state_view(index: int, doc: str, attr: str = "_s") -> property:
    """A read-only property: element ``index`` of the state array ``self.<attr>``, as a float.

    Parameters
    ----------
    index : int
        The element of the state array.
    doc : str
        The property's docstring.
    attr : str, optional
        The instance attribute holding the array (default ``"_s"``).

    Returns
    -------
    property
    """
    return property(lambda self: float(getattr(self, attr)[index]), doc=doc)
