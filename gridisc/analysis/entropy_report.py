"""The entropy study's report: each of Rice et al.'s claims checked against measured numbers.

:data:`CLAIMS` is the one definition of each claim: what it needs from a study, how it is
measured, and the thresholds it is judged by. The report judges a claim only when the study
holds the data it needs (otherwise it says "not enough data (needs ...)"), and
``tests/test_entropy_claims.py`` asserts the same verdicts from the same definitions.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Callable

import numpy as np

from gridisc.analysis.entropy import STEP_DEPENDENCE
from gridisc.analysis.plots import reference, select, usable

INTEGRAL = "entropy_change_integral"
PROBE = "entropy_change_at_r1.125"

# The thresholds, each with what was measured (docs/entropy_study.md):
ORDER_RANGE = (0.8, 1.2)        # "falls as dr": first order; measured 0.89 (nr 100..1000)
                                # and 0.98 (100..10000)
Q_IRRELEVANT_RATIO = 1.05       # max/min over q <= 1; measured 1.000 at nr >= 1000
UNDERHEAT_RANGE = (2.0, 4.5)    # "about a factor 3"; measured 3.6 (nr = 1000 and 10000)
CONVERGED_CHANGE = 0.02         # between the two finest nr (>= 3000); measured 0.2 % (q = 1)
                                # to 1.6 % (q = 3) from 3000 to 10000
LEVELS_DIFFER = 0.05            # converged levels across q >= 1; measured 29 %
S_DEFICIT = 0.02                # post-shock s/s0 below the reference; measured 1.8 % (nr 1000),
                                # 1.65 % (10000); the scheme under-heats, never over-heats
DS_CLOSE = 0.10                 # the paper's "close" read for the entropy change; measured -13 %
REF_CONVERGED = 0.005           # HLLC between its two finest nr; measured 0.23 %
REF_NEIGHBOURS = 4.0            # ... those two nr at most this factor apart (the ladder steps by 3-3.3)
MIN_NR = 1000                   # a shock claim is judged only from runs this fine...
MIN_REF_NR = 3000               # ... against a reference at least this fine
MIN_CONV_NR = 3000              # convergence is judged only up to a finest nr this large
MIN_ORDER_NR = 100              # the linear order is fitted only to runs this fine: the error
                                # is asymptotic from there (0.89 over 100..1000, 0.98 over
                                # 100..10000), not below (nr = 10, 30, 100 fitted an order
                                # outside ORDER_RANGE and read "does not hold", 2026-12-25)

HOLDS, FAILS = "holds", "does not hold"


@dataclasses.dataclass(frozen=True)
class Claim:
    key: str
    text: str                      # the claim as the report words it
    needs: str                     # the data it needs, named in "not enough data (needs ...)"
    judge: Callable                # rows -> (holds: bool, evidence: str), or None: no data


@dataclasses.dataclass(frozen=True)
class Verdict:
    key: str
    text: str
    verdict: str                   # HOLDS, FAILS or "not enough data (needs ...)"
    evidence: str

    @property
    def holds(self) -> bool | None:
        """True or False when judged; None when the study lacks the data."""
        return {HOLDS: True, FAILS: False}.get(self.verdict)


def _zeus(rows, problem, **kw):
    return [r for r in select(rows, problem=problem, solver="zeus", **kw)
            if r.get("q") not in ("", None)]


def _ref(rows, measure):
    """(value, nr) of the shock reference, if it is fine enough to judge against."""
    v, nr = reference(rows, "shock", measure)
    return (v, nr) if v is not None and nr >= MIN_REF_NR else (None, None)


def _finest(rows, q, measure):
    """The finest ZEUS shock run at q that has ``measure``, if it is at least MIN_NR."""
    rs = [r for r in _zeus(rows, "shock", q=q) if measure in r]
    r = max(rs, key=lambda r: r["nr"], default=None)
    return r if r is not None and r["nr"] >= MIN_NR else None


def _linear_first_order(rows):
    pts = sorted((r["nr"], r["max_entropy_change"]) for r in _zeus(rows, "linear", q=0.0)
                 if "max_entropy_change" in r and r["nr"] >= MIN_ORDER_NR)
    if len(pts) < 3 or pts[-1][0] < 10 * pts[0][0]:
        return None
    n, e = np.array(pts, dtype=float).T
    order = -np.polyfit(np.log(n), np.log(e), 1)[0]
    return (ORDER_RANGE[0] < order < ORDER_RANGE[1],
            f"fitted order {order:.2f} over nr = {int(n[0])}..{int(n[-1])} "
            f"(max |Δs/s| from {e[0]:.3g} to {e[-1]:.3g})")


def _linear_q_irrelevant(rows):
    lin = [r for r in _zeus(rows, "linear") if r["q"] <= 1 and "max_entropy_change" in r]
    ev, ok = [], True
    for nr in sorted({r["nr"] for r in lin if r["nr"] >= MIN_NR}):
        vals = [r["max_entropy_change"] for r in lin if r["nr"] == nr]
        if len(vals) >= 2:
            ratio = max(vals) / min(vals)
            ok &= ratio < Q_IRRELEVANT_RATIO
            ev.append(f"nr={nr}: max/min over q <= 1 is {ratio:.3f}")
    return (ok, "; ".join(ev)) if ev else None


def _positive(v) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v) and v > 0


def _at_cfl(row) -> str:
    """", cfl=C" of a row that records its Courant number (a table before 2026-12-25 has
    none): the q = 0.5 factors depend on it (docs/entropy_study.md)."""
    c = row.get("cfl")
    return "" if c in (None, "") else f", cfl={float(c):g}"


def _q05_underheats(rows):
    ref, rnr = _ref(rows, INTEGRAL)
    r = _finest(rows, 0.5, INTEGRAL)
    if ref is None or r is None:
        return None
    if not _positive(r[INTEGRAL]):
        return None
    ratio = ref / r[INTEGRAL]
    ref_p = _ref(rows, PROBE)[0]
    extra = f", {ref_p / r[PROBE]:.2f} for Δs/s at r = 1.125" \
        if ref_p and usable(r, PROBE) and _positive(r.get(PROBE)) else ""
    return (UNDERHEAT_RANGE[0] < ratio < UNDERHEAT_RANGE[1],
            f"at nr={r['nr']}{_at_cfl(r)}: HLLC (nr={rnr}) / ZEUS q=0.5 = {ratio:.2f} for "
            f"∫|Δs/s| dr{extra}")


def _q05_underheats_probe(rows):
    """The same factor in the cleaner measure, Δs/s at r = 1.125 inside the shocked shell,
    judged as a claim of its own (until 2026-12-25 it was only quoted beside the integral's,
    and the claim held while this ratio was 4.7, outside the range)."""
    ref, rnr = _ref(rows, PROBE)
    r = _finest(rows, 0.5, PROBE)
    # a probe of no shocked gas (zero, NaN, or said so by the run) is not enough data
    if ref is None or r is None or not _positive(r[PROBE]) or r.get("probes_resolved") is False:
        return None
    ratio = ref / r[PROBE]
    return (UNDERHEAT_RANGE[0] < ratio < UNDERHEAT_RANGE[1],
            f"at nr={r['nr']}{_at_cfl(r)}: HLLC (nr={rnr}) / ZEUS q=0.5 = {ratio:.2f} for Δs/s at "
            f"r = 1.125")


def _q_ge_1_converges(rows):
    shock = [r for r in _zeus(rows, "shock") if r["q"] >= 1 and INTEGRAL in r]
    nrs = sorted({r["nr"] for r in shock})
    if len(nrs) < 2 or nrs[-1] < MIN_CONV_NR:
        return None
    lo, hi = nrs[-2], nrs[-1]
    ev, ok, levels = [], True, []
    for q in sorted({r["q"] for r in shock}):
        a, b = (select(shock, q=q, nr=n) for n in (hi, lo))
        if a and b:
            a, b = a[0][INTEGRAL], b[0][INTEGRAL]
            ch = abs(a / b - 1)
            ok &= ch < CONVERGED_CHANGE
            levels.append(a)
            ev.append(f"q={q:g}: {b:.4g} -> {a:.4g} ({ch:.1%})")
    if len(levels) < 2:
        return None
    # "a level that depends on q": more viscosity, more heating, and clearly so
    monotone = all(x < y for x, y in zip(levels, levels[1:]))
    spread = max(levels) / min(levels) - 1
    return (ok and monotone and spread > LEVELS_DIFFER,
            f"∫|Δs/s| dr from nr={lo} to {hi}: " + "; ".join(ev) +
            f"; the converged levels differ by {spread:.1%} across q >= 1"
            f"{', monotone in q' if monotone else ', not monotone in q'}")


def _q141_entropy(rows):
    ref_p, rnr = _ref(rows, PROBE)
    r = _finest(rows, 1.41, PROBE)
    # a probe the run says measures no shocked gas is not enough data (as in the probe claim)
    if ref_p is None or r is None or r.get("probes_resolved") is False:
        return None
    deficit = 1 - (1 + r[PROBE]) / (1 + ref_p)       # the fraction s falls short
    return (0 < deficit < S_DEFICIT,
            f"at nr={r['nr']}: s/s0 behind the shock (r = 1.125) is {deficit:.2%} below "
            f"HLLC nr={rnr}")


def _q141_change(rows):
    ref, rnr = _ref(rows, INTEGRAL)
    r = _finest(rows, 1.41, INTEGRAL)
    if ref is None or r is None:
        return None
    d = r[INTEGRAL] / ref - 1
    ref_p = _ref(rows, PROBE)[0]
    extra = f", Δs/s at r = 1.125 {r[PROBE] / ref_p - 1:+.1%}" \
        if ref_p and usable(r, PROBE) else ""
    return (abs(d) < DS_CLOSE,
            f"at nr={r['nr']}: ∫|Δs/s| dr {d:+.1%}{extra} relative to HLLC nr={rnr}")


def _reference_converged(rows):
    h = sorted((r for r in select(rows, problem="shock", solver="hllc") if INTEGRAL in r),
               key=lambda r: r["nr"])
    # two neighbouring grids (the default ladder's steps are a factor 3-3.3): a change over
    # a factor 100 of nr (a small study's nr=300 against 30000) is no convergence test, and
    # was judged "does not hold" before 2026-12-25
    if len(h) < 2 or h[-1]["nr"] < 10000 or h[-2]["nr"] * REF_NEIGHBOURS < h[-1]["nr"]:
        return None
    ch = abs(h[-1][INTEGRAL] / h[-2][INTEGRAL] - 1)
    return (ch < REF_CONVERGED,
            f"HLLC ∫|Δs/s| dr changes by {ch:.2%} from nr={h[-2]['nr']} to {h[-1]['nr']}")


CLAIMS = (
    Claim("linear_first_order", "linear, q = 0: the entropy error falls as dr",
          f"linear ZEUS runs at q = 0 on 3 or more nr >= {MIN_ORDER_NR} spanning a factor 10",
          _linear_first_order),
    Claim("linear_q_irrelevant",
          f"linear: q <= 1 makes no difference at nr >= {MIN_NR} "
          f"(max/min < {Q_IRRELEVANT_RATIO:g})",
          f"linear ZEUS runs at two or more q <= 1 at one nr >= {MIN_NR}", _linear_q_irrelevant),
    Claim("q05_underheats", "shock: q = 0.5 under-heats by about a factor 3 "
          f"({UNDERHEAT_RANGE[0]:g} to {UNDERHEAT_RANGE[1]:g})",
          f"shock ZEUS q = 0.5 at nr >= {MIN_NR} and HLLC at nr >= {MIN_REF_NR}",
          _q05_underheats),
    Claim("q05_underheats_probe", "shock: q = 0.5 under-heats the shocked shell by about a "
          f"factor 3 ({UNDERHEAT_RANGE[0]:g} to {UNDERHEAT_RANGE[1]:g}) at r = 1.125",
          f"shock ZEUS q = 0.5 at nr >= {MIN_NR} and HLLC at nr >= {MIN_REF_NR}",
          _q05_underheats_probe),
    Claim("q_ge_1_converges", "shock: q >= 1 converges (change < "
          f"{CONVERGED_CHANGE:.0%}), to a level that depends on q",
          f"shock ZEUS runs at two or more q >= 1, each at two nr, the finer >= {MIN_CONV_NR}",
          _q_ge_1_converges),
    Claim("q141_entropy", "shock: q = 1.41 gives the post-shock entropy s of the reference "
          f"(at most {S_DEFICIT:.0%} low)",
          f"shock ZEUS q = 1.41 at nr >= {MIN_NR} and HLLC at nr >= {MIN_REF_NR}",
          _q141_entropy),
    Claim("q141_change", "shock: q = 1.41 gives the entropy change of the reference "
          f"(within {DS_CLOSE:.0%})",
          f"shock ZEUS q = 1.41 at nr >= {MIN_NR} and HLLC at nr >= {MIN_REF_NR}",
          _q141_change),
    Claim("reference_converged", "the HLLC reference is converged "
          f"(change < {REF_CONVERGED:.1%} between its two finest nr)",
          f"shock HLLC runs at two nr at most a factor {REF_NEIGHBOURS:g} apart, the finer "
          ">= 10000", _reference_converged),
)


def judge(rows) -> list[Verdict]:
    """Every claim of :data:`CLAIMS`, judged on ``rows`` where they hold enough data."""
    out = []
    for c in CLAIMS:
        res = c.judge(rows)
        if res is None:
            out.append(Verdict(c.key, c.text, f"not enough data (needs {c.needs})", ""))
        else:
            out.append(Verdict(c.key, c.text, HOLDS if res[0] else FAILS, res[1]))
    return out


def _secs(x: float) -> str:
    """A duration in seconds, to three figures below 100 s (before 2026-12-25 the report
    rounded a small study's 0.143 s of runs to "0 s", and a 0.0129 s run to 0.01)."""
    return f"{x:.3g}" if x < 100 else f"{x:.0f}"


def verdict(rows, key: str) -> Verdict:
    (v,) = [v for v in judge(rows) if v.key == key]
    return v


def _val(rows, **kw):
    r = select(rows, **kw)
    return r[0] if r else None


def _fmt(x, digits=3, zeros=False):
    """``x`` to ``digits`` significant figures; ``zeros`` keeps trailing zeros (a radius of
    1.13998 is 1.1400 among 1.1357s, not 1.14)."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:#.{digits}g}" if zeros else f"{x:.{digits}g}"


def cell(x) -> str:
    """A markdown table cell: ``|`` escaped, newlines folded."""
    return str(x).replace("|", "\\|").replace("\n", " ")


#: the notes by which a run says its measures are not the test's (a pulse under two cells,
#: waves past the linear regime, a shocked shell the grid cannot hold): its values are
#: marked ‡ in the report's tables (before 2026-12-25 only unresolved probes were, and a
#: study at nr = 5 printed a linear max of 3.8e-13 unmarked)
UNTRUSTED_NOTES = {"pulse_note": "the pulse spans under two cells",
                   "linear_note": "the waves are past the linear regime",
                   "shock_note": "the grid does not hold the shocked shell, or a wave has "
                                 "reached the outer edge"}
#: significant figures of a table's values: the shock radius's q dependence lies in the
#: fourth and fifth (1.1357 at q = 0 against 1.1428 for HLLC: all 1.14 at three)
DIGITS = {"shock_radius": 5}


def _grid_table(rows, problem, measure, qs, nrs):
    """The measure's table, q against nr; a probe value its run says measures no shocked
    gas (:func:`usable`) in parentheses with a dagger, a value of a run with one of
    :data:`UNTRUSTED_NOTES` with a double dagger, and a line below for each."""
    head = "| q \\ nr | " + " | ".join(str(n) for n in nrs) + " |"
    out = [head, "|" + " --- |" * (len(nrs) + 1)]
    marked = False
    noted: set = set()
    digits, zeros = DIGITS.get(measure, 3), measure in DIGITS

    def show(r):
        nonlocal marked
        if not r or measure not in r:
            return "—"
        notes = [k for k in UNTRUSTED_NOTES if r.get(k)]
        noted.update(notes)
        tail = "‡" if notes else ""
        if usable(r, measure):
            return _fmt(r[measure], digits, zeros) + tail
        marked = True
        return f"({_fmt(r[measure], digits, zeros)})†" + tail
    for q in qs:
        cells = [show(_val(rows, problem=problem, solver="zeus", q=q, nr=n)) for n in nrs]
        out.append(f"| {q:g} | " + " | ".join(cells) + " |")
    h = [_val(rows, problem=problem, solver="hllc", nr=n) for n in nrs]
    if any(h):
        out.append("| HLLC | " + " | ".join(show(x) for x in h) + " |")
    if marked:
        out += ["", "† the run says this probe measures no shocked gas (its "
                "`probe_resolved_at_r<rp>` false: at that nr it lies inside the contact's "
                "smeared zone or less than two cells behind the shock); the claims and "
                "figures leave these out."]
    if noted:
        out += ["", "‡ the run says its measures are not the test's: "
                + "; ".join(f"{UNTRUSTED_NOTES[k]} (`{k}` in table.csv)"
                            for k in UNTRUSTED_NOTES if k in noted) + "."]
    return "\n".join(out)


def beyond(rows) -> list[str]:
    out = []
    shock = select(rows, problem="shock", solver="zeus")
    if not shock:
        return out
    nrs = sorted({r["nr"] for r in shock})
    if len(nrs) >= 2 and any(r["q"] == 1.41 for r in shock):
        a = _val(rows, problem="shock", solver="zeus", q=1.41, nr=nrs[-1])
        b = _val(rows, problem="shock", solver="zeus", q=1.41, nr=nrs[-2])
        if a and b and all(INTEGRAL in x and "max_entropy_change" in x for x in (a, b)):
            # what the numbers say, not a sentence written in advance: the maximum is called
            # the poorer measure only when it moved more than both of the others (it was
            # always called so until 2026-12-25, whatever the figures); the probe only where
            # both runs say it measured shocked gas (before 2026-12-25 an unresolved nr=100
            # probe, 25 % off, made this sentence)
            dm = abs(a['max_entropy_change'] / b['max_entropy_change'] - 1)
            di = abs(a[INTEGRAL] / b[INTEGRAL] - 1)
            probes = all(usable(x, PROBE) for x in (a, b))
            dp = abs(a[PROBE] / b[PROBE] - 1) if probes else 0.0
            others = "the others" if probes else "the integral"
            verdict = (f"converges more slowly than {others}" if dm > max(di, dp) else
                       f"does not converge more slowly than {others} here")
            if probes:
                tail = f" and Δs/s at r = 1.125 by {dp:.1%}."
            elif all(PROBE in x for x in (a, b)):
                bad = b if not usable(b, PROBE) else a
                tail = (f" (the probe at r = 1.125 is left out: at nr = {bad['nr']} its run "
                        f"says it measures no shocked gas).")
            else:
                tail = "."                            # no probe at r = 1.125 in the study
            out.append(f"The grid maximum of |Δs/s| in the shock problem (a narrow peak next "
                       f"to the contact discontinuity) {verdict}: at q = 1.41 it changes by "
                       f"{dm:.1%} from nr={nrs[-2]} to {nrs[-1]}, while ∫|Δs/s| dr changes by "
                       f"{di:.1%}{tail}")
    ref_i, ref_nr = reference(rows, "shock", INTEGRAL)
    if ref_i:
        for tol in (0.10, 0.05):
            for solver, q in (("zeus", 1.41), ("zeus", 2.0), ("hllc", None)):
                runs = sorted((r for r in select(rows, problem="shock", solver=solver)
                               if (q is None or r["q"] == q)
                               and not (solver == "hllc" and r["nr"] == ref_nr)),
                              key=lambda r: r["nr"])
                name = "HLLC" if solver == "hllc" else f"ZEUS q = {q:g}"
                if not runs:
                    continue
                # the coarsest nr from which every finer run of the study stays within tol
                good = None
                for k in range(len(runs) - 1, -1, -1):
                    if abs(runs[k][INTEGRAL] / ref_i - 1) < tol:
                        good = runs[k]
                    else:
                        break
                if good:
                    out.append(f"{name} is within {tol:.0%} of the reference's ∫|Δs/s| dr from "
                               f"nr = {good['nr']} on; that run took "
                               f"{_secs(good['wall_time_s'])} s "
                               f"({good['cell_updates_per_s'] / 1e6:.1f} M cell updates/s).")
                else:
                    out.append(f"{name} is not within {tol:.0%} of the reference's ∫|Δs/s| dr "
                               f"at the finest nr of the study.")
    return out


def _word(v) -> str:
    if isinstance(v, (list, tuple)):
        return ",".join(_word(x) for x in v)
    if isinstance(v, float):
        return f"{v:g}" if float(f"{v:g}") == v else repr(v)
    return str(v)


def regenerate_command(opts) -> str:
    """The command that runs this study again: every key with the value it had (lists in
    full), so defaults changed later do not change what it reproduces."""
    import shlex
    words = [f"{k}={_word(v)}" for k, v in opts.items()]
    return "python -m gridisc study entropy " + " ".join(shlex.quote(w) for w in words)


def write_report(rows, opts, figs, wall_s: float) -> Path:
    path = Path(opts["outdir"]) / "report.md"
    qs = sorted({r["q"] for r in select(rows, solver="zeus")})
    nrs = sorted({r["nr"] for r in rows if r["problem"] in ("linear", "shock")})
    from gridisc.version import code_version
    lines = ["# Entropy-convergence study (Rice et al. 2014, Sect. 4)", "",
             f"gridisc {code_version()}.", "",
             f"Regenerate (from the directory it was run in): `{regenerate_command(opts)}` "
             f"(this run: {_secs(wall_s)} s on {opts['workers']} worker(s); runs already on "
             f"disk are reused; the runs' own wall times add up to "
             f"{_secs(sum(r['wall_time_s'] for r in rows))} s). One row per run in `table.csv`.",
             "",
             "The reference for `shock` and `linear` is the Godunov-HLLC solver at its highest "
             "nr; its own uncertainty is stated below. `riemann` is checked against the exact "
             "solution.", "",
             f"Every run's Courant number: cfl = {opts['cfl']:g}. At q < 1 the shock's "
             f"heating depends on it (the runs' `timestep_note`: {STEP_DEPENDENCE}), so the "
             "q = 0.5 factors below hold at this cfl.", "",
             "## The paper's claims, checked", "",
             "| claim | verdict | measured |", "| --- | --- | --- |"]
    for v in judge(rows):
        lines.append(f"| {cell(v.text)} | **{cell(v.verdict)}** | {cell(v.evidence) or '—'} |")
    lines += ["", "## Beyond the paper", ""] + [f"- {b}" for b in beyond(rows)]
    for prob, measure in (("linear", "max_entropy_change"), ("shock", "max_entropy_change"),
                          ("shock", INTEGRAL), ("shock", PROBE), ("shock", "shock_radius")):
        if select(rows, problem=prob):
            lines += ["", f"## `{prob}`: {measure}", "", _grid_table(rows, prob, measure, qs,
                                                                       nrs)]
    lines += ["", "## Figures", ""] + [f"![{f.stem}]({f.name})" for f in figs]
    path.write_text("\n".join(lines) + "\n")
    return path
