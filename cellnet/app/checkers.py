"""The basic value checkers of scene schemas and the scene error.

A checker takes ``(key, value)`` and returns the normalised value or raises
:class:`SceneError` naming the key (``table.key``) and what was expected. These are the
words every other part of the schema vocabulary (:mod:`cellnet.app.schema`: fields,
boundaries, run and output tables) and the regions (:mod:`cellnet.app.regions`) are built
from; :mod:`cellnet.app.schema` re-exports them.
"""
from __future__ import annotations

import math


class SceneError(ValueError):
    """A scene key is unknown, misplaced, or has a bad value.

    Attributes
    ----------
    key : str
        The offending key, ``table.key`` (``table`` alone for a table, ``scene`` for the
        scene as a whole).
    message : str
        What was expected (and what was found).
    line : int or None
        The key's line in the TOML file, when the scene was read from a file.
    """

    def __init__(self, key, message=None, line=None):
        if message is None:  # one string "key: message"
            key, _, message = str(key).partition(": ")
        self.key, self.message, self.line = key, message, line
        where = f" (line {line})" if line else ""
        super().__init__(f"{key}{where}: {message}")


def is_number(v):
    """True for an int or float that is not a bool."""
    return not isinstance(v, bool) and isinstance(v, (int, float))


def bad(key, expected, v):
    """Raise the :class:`SceneError` "expected ``expected``, got ``v``" on ``key``."""
    raise SceneError(key, f"expected {expected}, got {v!r}")


def number(expected="a finite number", ok=lambda x: True, allow_inf=False):
    """A checker of one number (``allow_inf``: also +-inf) satisfying ``ok``."""
    what = expected if expected.startswith("a") else f"a number {expected}"

    def check(key, v):
        if not is_number(v) or math.isnan(v) or (math.isinf(v) and not allow_inf):
            bad(key, what, v)
        if not ok(float(v)):
            bad(key, what, v)
        return float(v)
    check.expected = what
    return check


def integer(expected="an integer", ok=lambda x: True):
    """A checker of one integer (not a bool) satisfying ``ok``."""
    def check(key, v):
        if isinstance(v, bool) or not isinstance(v, int) or not ok(v):
            bad(key, expected, v)
        return int(v)
    check.expected = expected
    return check


def boolean():
    """A checker of ``true`` or ``false``."""
    def check(key, v):
        if not isinstance(v, bool):
            bad(key, "true or false", v)
        return v
    check.expected = "true or false"
    return check


def choice(*options):
    """A checker of one of ``options``."""
    def check(key, v):
        if v not in options:
            bad(key, "one of " + ", ".join(repr(o) for o in options), v)
        return v
    check.expected = "one of " + ", ".join(repr(o) for o in options)
    return check


def numbers(expected="a non-empty list of finite numbers", ok=lambda x: True, length=None):
    """A checker of a non-empty list of finite numbers (of ``length`` when given)."""
    def check(key, v):
        if not isinstance(v, list) or not v or (length is not None and len(v) != length):
            bad(key, expected, v)
        out = []
        for i, x in enumerate(v):
            if not is_number(x) or not math.isfinite(x) or not ok(float(x)):
                bad(f"{key}[{i}]", expected.replace("a non-empty list of", "").strip()
                    or "a finite number", x)
            out.append(float(x))
        return out
    check.expected = expected
    return check
