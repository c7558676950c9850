"""Text from a profile (its name, its MCU, the file it came from) made safe for the place it
is written in the generated tree (issue 30).  The profile layer already refuses unplain names
(``profile_rules``); these escape again at emission so no string can end a comment, start a
line of the Makefile, whatever reaches them.  (No profile text enters a C string literal.)
"""

from __future__ import annotations

import re

#: the longest text written into one comment (a longer one is cut, with "...")
COMMENT_MAX = 200


def _ascii(text: str) -> str:
    """Printable ASCII: any other character (line breaks, control characters, non-ASCII, the
    backslash) as ``\\uXXXX`` text."""
    out = []
    for ch in text:
        o = ord(ch)
        if 0x20 <= o < 0x7F and ch != "\\":
            out.append(ch)
        else:
            out.append(f"\\u{o:04x}" if o <= 0xFFFF else f"\\U{o:08x}")
    return "".join(out)


def comment_text(text: str, limit: int = COMMENT_MAX) -> str:
    """``text`` for the inside of a C ``/* */`` comment or a Makefile ``#`` comment: one line of
    printable ASCII with no ``*/`` or ``/*`` (which end or nest a C comment), no ``??``
    (trigraphs) and no backslash (a line continuation); at most ``limit`` characters."""
    s = _ascii(text)
    # the escapes' backslashes are the only ones left; spell them so no backslash remains
    s = s.replace("\\u", "U+").replace("\\U", "U+")
    s = re.sub(r"\*(?=/)", "* ", s)
    s = re.sub(r"/(?=\*)", "/ ", s)
    s = re.sub(r"\?(?=\?)", "? ", s)
    return s if len(s) <= limit else s[: limit - 3] + "..."


__all__ = ["COMMENT_MAX", "comment_text"]
