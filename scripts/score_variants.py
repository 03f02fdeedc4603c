"""Scores variants of a mapper's parameters on the report's building cases
(the six thesis scenes and the CARMEN buildings, as `radarmap report` builds
and scores them), building each case once: about a minute for the default
algorithm on all ten, where `radarmap report` takes several.

    .venv/bin/python scripts/score_variants.py default: lam5:lam=0.5 'p7:prior=0.7,thin=false'
    .venv/bin/python scripts/score_variants.py --algorithm thesis --cases intel,aces base:
    .venv/bin/python scripts/score_variants.py --cases intel,aces --carmen-mount-yaw-deg 0 --cache /tmp/cases default:

`--carmen-mount-yaw-deg 0` drives the CARMEN buildings with the sensor facing
forward instead of the report's side-facing mount (a check of generality:
the report's cases are all side-facing or sweeping). `--cache DIR` keeps each
built case there (pickled, keyed by case and mount) for the next run.

A variant is NAME:KEY=VALUE,... (an empty list = the defaults); values are
read as numbers where they are, true/false as booleans, else as text. Prints
recall, precision, wall F1 and holes per case and variant, then each
variant's mean F1; `--json FILE` writes the scores too. This is a development
tool, not a claim: the report is the measurement.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pickle
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from radarmap.atomic import write_bytes, write_text
from radarmap.errors import RadarmapError
from radarmap.pipeline.report.cases import FULL, build_case, case_table, missing_note, shared_data_dir
from radarmap.pipeline.report.scoring import build_map, case_params, score_case


def parse_variant(spec: str) -> tuple[str, dict[str, Any]]:
    """'name:k=v,k=v' → (name, {k: v}); exits with a message naming a bad item."""
    name, _, items = spec.partition(":")
    if not name:
        sys.exit(f"score_variants: variant {spec!r} has no name (expected NAME:KEY=VALUE,...)")
    params: dict[str, Any] = {}
    for item in filter(None, items.split(",")):
        key, sep, text = item.partition("=")
        if not sep or not key:
            sys.exit(f"score_variants: variant {name!r}: item {item!r} is not KEY=VALUE")
        value: Any = {"true": True, "false": False}.get(text, text)
        try:
            value = float(text)
        except ValueError:
            pass
        params[key] = value
    return name, params


def seeds(text: str) -> list[int]:
    """'1-4' or '1,3,5' → seeds."""
    if "-" in text:
        lo, hi = (int(v) for v in text.split("-"))
        return list(range(lo, hi + 1))
    return [int(v) for v in text.split(",")]


def cached_case(d, budget, work: Path, cache: Path | None):
    """build_case, kept in `cache` (if given) under the case's name and mount."""
    if cache is None:
        return build_case(d, budget, work)
    path = cache / f"{d.name}-yaw{budget.carmen_mount_yaw_deg:g}.pkl"
    if path.is_file():
        return pickle.loads(path.read_bytes())
    case = build_case(d, budget, work)
    cache.mkdir(parents=True, exist_ok=True)
    write_bytes(path, pickle.dumps(case))
    return case


def add_case_options(ap: argparse.ArgumentParser) -> None:
    """The options that choose how the cases are built (also map_errors.py's)."""
    ap.add_argument("--carmen-mount-yaw-deg", type=float, default=FULL.carmen_mount_yaw_deg,
                    help="the CARMEN drives' sensor yaw (90 side-facing, as the report; 0 forward)")
    ap.add_argument("--cache", type=Path, help="keep built cases in this folder for the next run")


def case_budget(args: argparse.Namespace):
    """The report's budget with the mount `add_case_options` read."""
    return dataclasses.replace(FULL, carmen_mount_yaw_deg=args.carmen_mount_yaw_deg)


def score_all(variants: list[tuple[str, dict]], algorithm: str, cases: set[str] | None,
              budget=FULL, cache: Path | None = None) -> dict:
    """{variant: {case: scores}} over the report's cases with truth (Oxford has none)."""
    results: dict[str, dict[str, dict]] = {name: {} for name, _ in variants}
    with tempfile.TemporaryDirectory() as work:
        for d in case_table(budget, shared_data_dir()):
            if d.kind == "oxford" or (cases is not None and d.name not in cases):
                continue
            note = missing_note(d)
            if note:
                print(note, file=sys.stderr)
                continue
            case = cached_case(d, budget, Path(work), cache)
            for name, params in variants:
                t0 = time.perf_counter()
                try:
                    grid = build_map(case.measurements, algorithm, {**case_params(case, algorithm), **params},
                                     case.resolution_m)
                except RadarmapError as exc:
                    sys.exit(f"score_variants: variant {name!r}: {exc}")
                s = score_case(case, grid)
                results[name][case.name] = {k: s[k] for k in ("recall", "precision", "f1", "hole_fraction")}
                print(f"{case.name:24s} {name:14s} R {s['recall']:.3f} P {s['precision']:.3f} "
                      f"F1 {s['f1']:.3f} holes {100 * s['hole_fraction']:.1f} %  ({time.perf_counter() - t0:.1f} s)",
                      flush=True)
    return results


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("variants", nargs="*", default=["default:"], help="NAME:KEY=VALUE,...")
    ap.add_argument("--algorithm", default="arc-carving")
    ap.add_argument("--cases", help="comma-separated case names (default: all)")
    ap.add_argument("--json", type=Path, help="write the scores here")
    add_case_options(ap)
    args = ap.parse_args()
    variants = [parse_variant(v) for v in args.variants]
    cases = set(args.cases.split(",")) if args.cases else None
    results = score_all(variants, args.algorithm, cases, case_budget(args), args.cache)
    for name, per_case in results.items():
        if per_case:
            f1 = [s["f1"] for s in per_case.values()]
            holes = max(s["hole_fraction"] for s in per_case.values())
            print(f"MEAN {name:14s} F1 {np.mean(f1):.4f} over {len(f1)} cases, worst holes {100 * holes:.1f} %")
    if args.json:
        write_text(args.json, json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
