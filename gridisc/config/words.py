"""The one parser of ``key=value`` command-line words, used by runs, studies, bench and sweep.

- :func:`split_words`: ``["a=1", "b=x"]`` -> ``[("a", "1"), ("b", "x")]``, in order. A word
  without ``=`` and a key given twice are errors (only the keys in ``repeatable``, such as
  ``config=``, may repeat: several config files stack).
- :func:`parse_words`: words over a table of defaults, for commands with a fixed set of keys
  (``study``, ``bench``); an unknown key names the closest one.
- :func:`split_list`: a list value ``a,b,c`` (commas inside parentheses do not split, so
  ``bracket(2,20)`` is one item); an empty list or an empty item is an error.
- :func:`parse_bracket`: ``bracket(lo,hi)`` -> ``(lo, hi)``, with lo < hi; None for any other
  value.

Every error is a one-line :class:`~gridisc.errors.ConfigError` naming what to change.
"""
from __future__ import annotations

import difflib
import math
import re
from typing import Any, Callable, Iterable

from gridisc.errors import ConfigError

_BRACKET = re.compile(r"^bracket\((.*)\)$")


def _where(where: str) -> str:
    return f"{where}: " if where else ""


def split_words(words: Iterable[str], *, where: str = "",
                repeatable: tuple[str, ...] = ("config",)) -> list[tuple[str, str]]:
    """Split ``key=value`` words into ordered pairs; a repeated key is an error."""
    pairs: list[tuple[str, str]] = []
    seen: dict[str, str] = {}
    for w in words:
        if not isinstance(w, str) or "=" not in w or w.startswith("="):
            raise ConfigError(f"{_where(where)}expected key=value, got {w!r}")
        k, v = w.split("=", 1)
        k, v = k.strip(), v.strip()
        if k in seen and k not in repeatable:
            raise ConfigError(f"{_where(where)}{k} is given twice ({k}={seen[k]} and {k}={v}); "
                              f"give it once")
        seen[k] = v
        pairs.append((k, v))
    return pairs


def unknown_key(key: str, known: Iterable[str], where: str = "") -> ConfigError:
    """The error for a key that is not one of ``known``, with the closest match."""
    known = list(known)
    close = difflib.get_close_matches(key, known, n=1)
    hint = f"; did you mean {close[0]}?" if close else ""
    return ConfigError(f"{_where(where)}unknown key {key!r}{hint} keys: {', '.join(known)}")


def parse_words(words: Iterable[str], defaults: dict[str, str], *,
                where: str = "") -> dict[str, str]:
    """``defaults`` updated by the words; every key must be one of the defaults' keys."""
    out = dict(defaults)
    for k, v in split_words(words, where=where, repeatable=()):
        if k not in defaults:
            raise unknown_key(k, defaults, where)
        out[k] = v
    return out


def split_list(value: str, key: str = "", *, where: str = "",
               allow_empty: bool = False) -> list[str]:
    """Split ``a,b,c`` at the commas outside parentheses; strip each item.

    An empty value is an empty list only with ``allow_empty``; an empty item (``a,,b``) is
    always an error.
    """
    items, depth, cur = [], 0, ""
    for ch in value:
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        if ch == "," and depth == 0:
            items.append(cur.strip())
            cur = ""
        else:
            cur += ch
    items.append(cur.strip())
    if all(not x for x in items):
        if allow_empty and items == [""]:
            return []
        raise ConfigError(f"{_where(where)}{key}= is an empty list; give at least one value")
    if any(not x for x in items):
        raise ConfigError(f"{_where(where)}{key}={value} has an empty item; "
                          f"write {key}=a,b,c")
    return items


def first_repeat(items: Iterable[Any]) -> Any:
    """The first item of ``items`` that an earlier one equals (hashable items), or None: a
    list word's repeat, which a command refuses rather than run or time the same thing
    twice (study entropy, bench)."""
    seen = set()
    for v in items:
        if v in seen:
            return v
        seen.add(v)
    return None


def convert_list(value: str, key: str, conv: Callable[[str], Any], what: str, *,
                 where: str = "", allow_empty: bool = False) -> list:
    """:func:`split_list`, each item converted by ``conv`` (an error names ``what``)."""
    out = []
    for x in split_list(value, key, where=where, allow_empty=allow_empty):
        try:
            out.append(conv(x))
        except ValueError:
            raise ConfigError(f"{_where(where)}{key}={value!r} must be a comma list of "
                              f"{what}") from None
    return out


def parse_bracket(value: str, key: str = "", *, where: str = "") -> tuple[float, float] | None:
    """``bracket(lo,hi)`` -> ``(lo, hi)`` (finite numbers, lo < hi); None if not a bracket."""
    m = _BRACKET.match(value.replace(" ", ""))
    if m is None:
        if value.replace(" ", "").startswith("bracket("):
            raise ConfigError(f"{_where(where)}{key}={value}: write {key}=bracket(lo,hi)")
        return None
    parts = m.group(1).split(",")
    try:
        lo, hi = (float(p) for p in parts)
    except ValueError:
        raise ConfigError(f"{_where(where)}{key}={value}: write {key}=bracket(lo,hi) with two "
                          f"numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ConfigError(f"{_where(where)}{key}={value}: the bracket ends must be finite")
    if not lo < hi:
        raise ConfigError(f"{_where(where)}{key}={value}: the bracket needs lo < hi")
    return lo, hi
