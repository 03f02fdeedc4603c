"""The claims the report checks against its own table: the default mapper's
targets, then the thesis's claims. `CLAIMS` is the list, in report order; each
claim reads the rows (and, for case roles such as a sweeping twin, the case
table) and returns its markdown lines, none when no case speaks to it."""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from radarmap.eval.visibility import max_f1
from radarmap.pipeline.report.cases import CaseDef
from radarmap.pipeline.report.markdown import fmt

# The done-when of the default mapper (issue "Maps a person would trust"):
# F1 ≥ min(thesis F1 + 0.15, 0.90) and holes ≤ 2 % of the truth walls on every
# scored case, mean F1 ≥ 0.80.
DEFAULT_F1_MARGIN = 0.15
DEFAULT_F1_CAP = 0.90
DEFAULT_MAX_HOLE_FRACTION = 0.02
DEFAULT_MEAN_F1 = 0.80


def _get(rows, case, algo, key):
    for r in rows:
        if r["case"] == case and r["algorithm"] == algo:
            return r.get(key)
    return None


def _scored_cases(rows: list[dict]) -> list[str]:
    """Cases with a truth map (scenes and CARMEN buildings), sorted."""
    return sorted({r["case"] for r in rows if r.get("kind") in ("scene", "carmen")})


def _reach(rows: list[dict], case: str, need: float) -> str:
    """A note when even a perfect map of the walls in the beam's line of sight
    scores below `need` — unless the map already finds more than those (walls
    seen through glass), when line of sight is no ceiling."""
    v = _get(rows, case, "arc-carving", "visible_recall")
    r = _get(rows, case, "arc-carving", "recall")
    if v is None or not math.isfinite(v) or max_f1(v) >= need or (r is not None and r > v):
        return ""
    return (f"; the beams had line of sight to {100 * v:.0f} % of its truth walls: a perfect map of those "
            f"scores {max_f1(v):.3f}")


def _pair(value: float, need: float) -> tuple[str, str]:
    """Both figures with 3 decimals, or more where 3 would show a miss as equal."""
    digits = 3
    while digits < 6 and value < need - 1e-9 and f"{value:.{digits}f}" == f"{need:.{digits}f}":
        digits += 1
    return f"{value:.{digits}f}", f"{need:.{digits}f}"


def default_claims(rows: list[dict], defs: list[CaseDef] | None = None) -> list[str]:
    """The default mapper's claims against the thesis algorithm, from the table."""
    pairs = [(c, _get(rows, c, "arc-carving", "f1"), _get(rows, c, "thesis", "f1"),
              _get(rows, c, "arc-carving", "hole_fraction")) for c in _scored_cases(rows)]
    pairs = [(c, a, t, h) for c, a, t, h in pairs if a is not None and t is not None]
    if not pairs:
        return []
    need = {c: min(t + DEFAULT_F1_MARGIN, DEFAULT_F1_CAP) for c, _, t, _ in pairs}
    met = [c for c, a, _, _ in pairs if a >= need[c] - 1e-9]
    shown = {c: _pair(a, need[c]) for c, a, _, _ in pairs}
    detail = "; ".join(f"{c}: {shown[c][0]} vs thesis {t:.3f} (needs {shown[c][1]}{_reach(rows, c, need[c])})"
                       for c, _, t, _ in pairs)
    holes_ok = [c for c, _, _, h in pairs if h is not None and math.isfinite(h) and h <= DEFAULT_MAX_HOLE_FRACTION]
    mean_f1 = float(np.mean([a for _, a, _, _ in pairs]))
    hole_detail = "; ".join(f"{c}: {100 * h:.1f} %" for c, _, _, h in pairs if h is not None and math.isfinite(h))
    return [
        f"- **The default mapper (arc-carving) beats the thesis by ≥ {DEFAULT_F1_MARGIN} wall F1 (or reaches "
        f"{DEFAULT_F1_CAP})** — {'holds' if len(met) == len(pairs) else 'does not hold'}: met on {len(met)} of "
        f"{len(pairs)} cases, above the thesis on {sum(a > t for _, a, t, _ in pairs)} ({detail}).",
        f"- **Its wall holes are at most {100 * DEFAULT_MAX_HOLE_FRACTION:.0f} % of the truth wall cells** — "
        f"{'holds' if len(holes_ok) == len(pairs) else 'does not hold'}: met on {len(holes_ok)} of {len(pairs)} "
        f"cases ({hole_detail}).",
        f"- **Its mean wall F1 over the cases is ≥ {DEFAULT_MEAN_F1}** — "
        f"{'holds' if mean_f1 >= DEFAULT_MEAN_F1 else 'does not hold'}: {mean_f1:.3f}.",
    ]


def normals_vs_bayes(rows: list[dict], defs: list[CaseDef] | None = None) -> list[str]:
    """Normals + confidence limiting vs plain Bayes: fewer holes."""
    pairs = [(c, _get(rows, c, "thesis", "holes"), _get(rows, c, "bayes", "holes")) for c in _scored_cases(rows)]
    pairs = [(c, a, b) for c, a, b in pairs if a is not None and b is not None]
    if not pairs:
        return []
    fewer = sum(a < b for _, a, b in pairs)
    tot_a, tot_b = sum(a for _, a, _ in pairs), sum(b for _, _, b in pairs)
    verdict = "holds" if fewer > len(pairs) / 2 and tot_a < tot_b else (
        "partly holds" if fewer or tot_a < tot_b else "does not hold")
    detail = "; ".join(f"{c}: {a} vs {b}" for c, a, b in pairs)
    return [f"- **Normals and confidence limiting reduce wall holes compared with plain Bayes** — "
            f"{verdict} here: the thesis algorithm has fewer holes in {fewer} of {len(pairs)} cases, "
            f"{tot_a} vs {tot_b} hole cells in total (thesis vs bayes: {detail})."]


def _sweep_verdict(t: dict) -> str:
    """The thesis algorithm's verdict from its (swept, stationary) figures."""
    (hw, hs0) = t["holes"]
    if hw < hs0:
        return "holds for the thesis algorithm"
    if hw == hs0:
        return (f"cannot be decided by holes for the thesis algorithm (both {hw}); sweeping "
                f"{'raises' if (t['auc'][0] or 0) > (t['auc'][1] or 0) else 'does not raise'} its AUC "
                f"({fmt(t['auc'][0])} vs {fmt(t['auc'][1])}) and coverage "
                f"({fmt(t['coverage'][0])} vs {fmt(t['coverage'][1])})")
    return "does not hold for the thesis algorithm"


def _sweep_claim(rows: list[dict], swept: str, still: str) -> list[str]:
    keys = ("holes", "recall", "auc", "coverage")
    hs = {a: {k: (_get(rows, swept, a, k), _get(rows, still, a, k)) for k in keys}
          for a in ("thesis", "thesis-line", "bayes", "octomap")}
    hs = {a: v for a, v in hs.items() if v["holes"][0] is not None and v["holes"][1] is not None}
    if not hs:
        return []
    verdict = _sweep_verdict(hs.get("thesis") or next(iter(hs.values())))
    others = [a for a in hs if a not in ("thesis", "thesis-line")]
    worse = [a for a in others if hs[a]["holes"][0] > hs[a]["holes"][1]]
    detail = "; ".join(f"{a}: holes {v['holes'][0]} vs {v['holes'][1]}, recall {fmt(v['recall'][0])} vs "
                       f"{fmt(v['recall'][1])}, AUC {fmt(v['auc'][0])} vs {fmt(v['auc'][1])}"
                       for a, v in hs.items())
    tail = (f" Without confidence limiting ({', '.join(worse)}) sweeping *adds* holes: walls swept at "
            "grazing angles return nothing and are cleared." if worse else "")
    return [f"- **Sweeping the sensor (±70°) reduces holes compared with a stationary sensor** — "
            f"{verdict} ({swept} vs {still}: {detail}).{tail}"]


def sweeping_vs_stationary(rows: list[dict], defs: list[CaseDef] | None = None) -> list[str]:
    """Sweeping vs a stationary sensor, for every case the table marks as a swept twin."""
    out: list[str] = []
    for d in defs or ():
        if d.swept_twin_of is not None:
            out += _sweep_claim(rows, d.name, d.swept_twin_of)
    return out


def glass_as_brick(rows: list[dict], defs: list[CaseDef] | None = None) -> list[str]:
    """Glass-filled doors registered as well as brick walls (6.4.1)."""
    glass = []
    for c in _scored_cases(rows):
        g, b = _get(rows, c, "thesis", "recall_glass"), _get(rows, c, "thesis", "recall_brick")
        st = _get(rows, c, "thesis", "see_through_cells")
        if g is not None and isinstance(g, float) and math.isfinite(g):
            glass.append((c, g, b, st))
    if not glass:
        return []
    detail = "; ".join(f"{c}: glass recall {fmt(g)} vs brick {fmt(b)}" for c, g, b, _ in glass)
    as_well = sum(b is not None and g >= 0.8 * b for _, g, b, _ in glass)
    return [f"- **Glass-filled doors are registered as well as brick walls** (6.4.1) — "
            f"{'holds' if as_well > len(glass) / 2 else 'partly holds: glass is registered, but weaker than brick (as thesis 7.1 says)'}"
            f" (thesis algorithm, wall cells found within the tolerance; {detail})."]


def returns_through_glass(rows: list[dict], defs: list[CaseDef] | None = None) -> list[str]:
    """Returns that show through glass and closed doors (6.4.1 F/D, 6.4.2 D, 6.4.3 E)."""
    st_rows = [(c, _get(rows, c, "thesis", "see_through_cells")) for c in _scored_cases(rows)
               if (_get(rows, c, "thesis", "see_through_region_cells") or 0) > 0]
    st_rows = [(c, v) for c, v in st_rows if v is not None]
    if not st_rows:
        return []
    n_with = sum(v > 0 for _, v in st_rows)
    return [f"- **Returns show through glass and closed doors** (6.4.1 F/D, 6.4.2 D, 6.4.3 E) — "
            f"{'holds' if n_with else 'does not hold'}: occupied map cells (thesis algorithm) in the region "
            f"the robot sees only through see-through walls: "
            + "; ".join(f"{c}: {v}" for c, v in st_rows) + "."]


CLAIMS: tuple[Callable[[list[dict], list[CaseDef] | None], list[str]], ...] = (
    default_claims, normals_vs_bayes, sweeping_vs_stationary, glass_as_brick, returns_through_glass,
)


def claims_markdown(rows: list[dict], defs: list[CaseDef] | None = None) -> str:
    """Every claim of CLAIMS, checked against the table's numbers."""
    out = [line for claim in CLAIMS for line in claim(rows, defs)]
    return "\n".join(out) if out else "- no case ran, nothing to check."
