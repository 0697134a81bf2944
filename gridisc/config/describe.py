"""``describe``: every valid key of a resolved configuration, and the Markdown tables of
the schemas (docs/parameters.md)."""
from __future__ import annotations

import dataclasses

from gridisc.config.params import default_of, fields_of
from gridisc.config.schema import Config

def describe(cfg: Config) -> str:
    """Every valid key of the active scene: the value it takes (with no overrides: its
    default), where that came from (and the code default if the scene changed it), its unit
    and its doc."""
    lines = []
    for sec, obj in cfg.sections.items():
        doc = (type(obj).__doc__ or "").strip().splitlines()[0] if type(obj).__doc__ else ""
        lines.append(f"[{sec}]  {doc}")
        for f in dataclasses.fields(obj):
            key = f"{sec}.{f.name}"
            v = getattr(obj, f.name)
            unit = f" [{f.metadata.get('unit')}]" if f.metadata.get("unit") else ""
            src = cfg.sources[key]
            code_default = default_of(f)
            if src != "default":
                src += f"; code default {code_default!r}"
            lines.append(f"  {key:<34} = {v!r:<14} ({src}){unit}")
            lines.append(f"      {f.metadata.get('doc', '')}{_allowed(f)}")
        lines.append("")
    return "\n".join(lines)


def _allowed(f: dataclasses.Field) -> str:
    """``; one of: a, b`` for a choice parameter, ``; range: > 0`` for a bounded number."""
    m = f.metadata
    if m.get("choices"):
        return f"; one of: {', '.join(map(str, m['choices']))}"
    lo, hi = m.get("lo"), m.get("hi")
    parts = []
    if lo is not None:
        parts.append(f"{'>' if m.get('lo_open') else '>='} {lo:g}")
    if hi is not None:
        parts.append(f"{'<' if m.get('hi_open') else '<='} {hi:g}")
    return f"; range: {' and '.join(parts)}" if parts else ""


def describe_markdown(sections: dict[str, type]) -> str:
    """Markdown tables of the given schemas (defaults, units, docs), for docs/parameters.md."""
    lines = []
    for sec, schema in sections.items():
        doc = (schema.__doc__ or "").strip().splitlines()[0]
        lines += [f"### `{sec}`", "", doc, "", "| key | default | unit | meaning |",
                  "| --- | --- | --- | --- |"]
        for f in fields_of(schema):
            m = f.metadata
            extra = f" (one of {', '.join(m['choices'])})" if m.get("choices") else ""
            lines.append(f"| `{sec}.{f.name}` | `{default_of(f)!r}` | {m.get('unit', '')} | "
                         f"{m.get('doc', '')}{extra} |")
        lines.append("")
    return "\n".join(lines)
