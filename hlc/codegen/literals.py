"""C literals for text that comes from the user: THE only way names reach generated C.

Model, variable and parameter names, units, descriptions and block labels are arbitrary text
(quotes, backslashes, ``*/``, newlines, ``??=`` trigraphs, non-ASCII).  They enter the C file only
as string literals built by `c_string`, which cannot be broken out of: every byte that is not
plain printable ASCII, and every character with a meaning inside a literal (``\\``, ``"``, ``?``),
is escaped, bytes as 3-digit octal so a following digit is never swallowed.  Comments get
`c_comment`, which keeps only characters that can neither end a comment nor splice lines.
"""

from __future__ import annotations

import math
import re

from hlc.codegen.errors import CodegenError

# Printable ASCII that is safe verbatim inside a C string literal (no \, ", ?).
_SAFE_IN_STRING = frozenset(
    c for c in (chr(i) for i in range(0x20, 0x7F)) if c not in '\\"?')
_ESCAPES = {"\\": "\\\\", '"': '\\"', "?": "\\?"}
# Any character outside _SAFE_IN_STRING (the same set, as one regex: much faster than a
# per-character test on the 100k names of a large model).
_UNSAFE_IN_STRING = re.compile(r'[^\x20\x21\x23-\x3e\x40-\x5b\x5d-\x7e]')


def c_string(text: str) -> str:
    """`text` as a C string literal (with the quotes); exact bytes, UTF-8 encoded."""
    if "\0" in text:
        raise CodegenError(f"a name or text contains a NUL character: {text!r}")
    if _UNSAFE_IN_STRING.search(text) is None:
        return f'"{text}"'
    out = ['"']
    for byte in text.encode("utf-8"):
        ch = chr(byte)
        if ch in _SAFE_IN_STRING:
            out.append(ch)
        elif ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        else:
            out.append(f"\\{byte:03o}")
    out.append('"')
    return "".join(out)


def c_string_or_null(text: str | None) -> str:
    """A literal, or NULL for an empty/absent text (the descriptor's optional fields)."""
    return c_string(text) if text else "NULL"


_COMMENT_UNSAFE = re.compile(r"[^A-Za-z0-9_.,:;()\[\]+\-=<> ]")


def c_comment(text: str, limit: int = 80) -> str:
    """`text` reduced to characters that are harmless in a /* */ comment (no `*`, `/`, `\\`,
    `?`, newlines or non-ASCII), cut to `limit` characters.  For readability only."""
    safe = _COMMENT_UNSAFE.sub("_", text)
    return safe if len(safe) <= limit else safe[: limit - 3] + "___"


def c_double(value: float) -> str:
    """A double literal that reads back as exactly `value` (shortest round-trip form)."""
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "HUGE_VAL" if value > 0 else "(-HUGE_VAL)"
    text = repr(float(value))
    if "." not in text and "e" not in text and "n" not in text:
        text += ".0"
    return text


def c_int(value: int) -> str:
    """An int32 literal (range-checked)."""
    if not -(2**31) <= value < 2**31:
        raise CodegenError(f"integer {value} does not fit the descriptor's int32 fields")
    return str(value)
