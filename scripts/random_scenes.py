"""Scores the default mapper and the thesis's on procedurally generated
buildings, none of which anyone tuned for: a generality check beside
`score_variants.py`'s ten report cases (docs/mapper.md, "Buildings nobody
tuned for").

    .venv/bin/python scripts/random_scenes.py --seeds 1-40
    .venv/bin/python scripts/random_scenes.py --seeds 1-40 default: ow:occluded_weight=0.05

Each seed draws one scene (radarmap's scene format, SPEC §4): a room 8–22 m ×
6–14 m with walls of concrete, brick or YTONG (0.2–0.5 m, one door), alcove
walls reaching in from them, up to three boxes (metal, aluminium, spruce,
cardboard, glass, brick) and a partition in the middle, point targets
(people); the robot drives a loop 1–2.2 m inside the walls, either way round,
the sensor mounted facing left, right, forward or 60° off either side, fixed
or sweeping ±30° / ±70°, at the sensor's Table 4.1 configuration and 50
measurements/s. Scored as `radarmap report` scores the thesis scenes (wall F1
within 0.3 m of the truth, within 8 m of the trajectory, 0.1 m cells; holes:
truth wall cells the map calls free). Prints one row per seed and variant,
then per variant the means, the cases below the report's target
min(thesis + 0.15, 0.90) and those with more than 2 % holes; `--json FILE`
writes the rows; `--draw 1,12 --picture F.png` draws those seeds' maps of
the first variant cell by cell against the truth (found green, false red,
missed dark blue, as `map_errors.py`). A development tool, not a claim.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from radarmap.atomic import atomic_path, write_text
from radarmap.eval.scene_truth import scene_truth
from radarmap.pipeline.report.cases import RESOLUTION_M, Case, _budgeted, _simulate
from radarmap.pipeline.report.scoring import build_map, score_case
from score_variants import parse_variant
from score_variants import seeds as parse_seeds

OUTER = ("concrete", "brick", "ytong")
INNER = ("brick", "ytong", "glass", "spruce", "concrete")
BOXES = ("metal", "spruce", "aluminium", "cardboard", "glass", "brick")
TABLE_4_1 = {"pattern": "saw", "slope": 128, "nincr": 512, "bw_mhz": 250, "divisor": 8, "samples": 288,
             "padding": 1}
RATE_HZ = 50.0
HOLES_MAX = 0.02


def _outer_walls(rng: np.random.Generator, w_m: float, h_m: float) -> list[dict]:
    """The room's four walls, one of them with a 1.2 m door."""
    material, thickness = str(rng.choice(OUTER)), float(rng.choice([0.2, 0.3, 0.5]))
    corners = [np.array(c, dtype=float) for c in ((0, 0), (w_m, 0), (w_m, h_m), (0, h_m))]
    door_side, door_at = int(rng.integers(4)), rng.uniform(0.2, 0.7)
    walls = []
    for k in range(4):
        a, b = corners[k], corners[(k + 1) % 4]
        pieces = [(a, b)]
        if k == door_side:
            u = (b - a) / np.linalg.norm(b - a)
            g0 = door_at * np.linalg.norm(b - a)
            pieces = [(a, a + g0 * u), (a + (g0 + 1.2) * u, b)]
        walls += [{"material": material, "thickness": thickness, "points": [p.tolist(), q.tolist()]}
                  for p, q in pieces]
    return walls


def _alcoves(rng: np.random.Generator, w_m: float, h_m: float, ring_m: float) -> list[dict]:
    """Short walls from the outer walls toward the robot's loop, ending 0.6 m before it."""
    corners = [np.array(c, dtype=float) for c in ((0, 0), (w_m, 0), (w_m, h_m), (0, h_m))]
    walls = []
    for _ in range(int(rng.integers(0, 4))):
        k = int(rng.integers(4))
        a, b = corners[k], corners[(k + 1) % 4]
        side_m = float(np.linalg.norm(b - a))
        u = (b - a) / side_m
        inward = np.array([-u[1], u[0]])  # the corners run anticlockwise
        if ring_m - 0.6 < 0.3 or side_m - 2 * (ring_m + 0.5) <= 0:
            continue
        p0 = a + rng.uniform(ring_m + 0.5, side_m - ring_m - 0.5) * u
        walls.append({"material": str(rng.choice(INNER)), "thickness": 0.15,
                      "points": [p0.tolist(), (p0 + (ring_m - 0.6) * inward).tolist()]})
    return walls


def _middle(rng: np.random.Generator, box: tuple[float, float, float, float]) -> list[dict]:
    """Boxes and a partition inside the loop (0.8 m clear of it)."""
    x0, x1, y0, y1 = box
    walls = []
    for _ in range(int(rng.integers(0, 4))):
        if x1 - x0 < 0.6 or y1 - y0 < 0.6:
            break
        w, h = rng.uniform(0.3, min(3.0, x1 - x0)), rng.uniform(0.3, min(2.5, y1 - y0))
        x, y = rng.uniform(x0, x1 - w), rng.uniform(y0, y1 - h)
        walls.append({"material": str(rng.choice(BOXES)), "thickness": 0.05, "closed": True,
                      "points": [[x, y], [x + w, y], [x + w, y + h], [x, y + h]]})
    if rng.random() < 0.5 and x1 - x0 > 2:
        x = rng.uniform(x0, x1)
        walls.append({"material": str(rng.choice(INNER)), "thickness": 0.1, "points": [[x, y0], [x, y1]]})
    return walls


def _random_sensor(rng: np.random.Generator) -> tuple[dict[str, Any], float, float]:
    """The sensor at Table 4.1 and RATE_HZ, mounted facing left, right, forward
    or 60° off either side, fixed or sweeping: (scene entry, yaw °, sweep ±°)."""
    yaw_deg = float(rng.choice([90, -90, 0, 60, -60]))
    sensor: dict[str, Any] = {"mount": {"x": 0.0, "y": 0.0, "z": 0.5, "yaw_deg": yaw_deg}, "rate_hz": RATE_HZ,
                              "config": dict(TABLE_4_1)}
    sweep_deg = float(rng.choice([0, 0, 30, 70]))
    if sweep_deg:
        sensor["sweep"] = {"amplitude_deg": sweep_deg, "period_s": float(rng.choice([4, 6, 10]))}
    return sensor, yaw_deg, sweep_deg


def random_scene(seed: int) -> dict:
    """One procedural building as a scene dict (SPEC §4)."""
    rng = np.random.default_rng(seed)
    w_m, h_m, ring_m = rng.uniform(8, 22), rng.uniform(6, 14), rng.uniform(1.0, 2.2)
    middle = (ring_m + 0.8, w_m - ring_m - 0.8, ring_m + 0.8, h_m - ring_m - 0.8)
    walls = _outer_walls(rng, w_m, h_m) + _alcoves(rng, w_m, h_m, ring_m) + _middle(rng, middle)
    loop = [[ring_m, ring_m], [w_m - ring_m, ring_m], [w_m - ring_m, h_m - ring_m], [ring_m, h_m - ring_m],
            [ring_m, ring_m]]
    if rng.random() < 0.5:
        loop = loop[::-1]
    sensor, yaw_deg, sweep_deg = _random_sensor(rng)
    x0, x1, y0, y1 = middle
    targets = [{"kind": "point", "position": [float(rng.uniform(x0, max(x0 + 0.1, x1))),
                                              float(rng.uniform(y0, max(y0 + 0.1, y1)))], "rcs_dbsm": -1}
               for _ in range(int(rng.integers(0, 3)))]
    walls_material = walls[0]["material"]
    return {"version": 1, "name": f"random-{seed}",
            "description": f"{walls_material} {w_m:.1f} × {h_m:.1f} m, mount {yaw_deg:+.0f}°, sweep ±{sweep_deg:.0f}°",
            "walls": walls, "targets": targets,
            "robot": {"trajectory": {"speed": 0.3, "turn_rate_deg_s": 30, "waypoints": loop}},
            "sensor": sensor, "ceiling": {"height_m": 3.0, "material": "concrete"}, "seed": seed}


def random_corridor(seed: int) -> dict:
    """One procedural corridor (SPEC §4): 16–35 m long, 1.8–3.2 m wide, with
    doorways (some with a room behind), inset doors and a closed end; the robot
    drives down its middle and back, the sensor mounted as in `random_scene`."""
    rng = np.random.default_rng(10_000 + seed)
    length_m, width_m = rng.uniform(16, 35), rng.uniform(1.8, 3.2)
    material = str(rng.choice(OUTER))
    walls = [{"material": material, "thickness": 0.3, "points": [[0, 0], [0, width_m]]},
             {"material": material, "thickness": 0.3, "points": [[length_m, 0], [length_m, width_m]]}]
    for y, side in ((0.0, -1.0), (width_m, 1.0)):
        x = 0.0
        while x < length_m:
            gap_at = min(length_m, x + rng.uniform(2.5, 6.0))
            walls.append({"material": material, "thickness": 0.2, "points": [[x, y], [gap_at, y]]})
            x = gap_at + 1.0
            if x >= length_m:
                break
            if rng.random() < 0.5:  # a room behind the doorway
                depth = rng.uniform(2.5, 5.0)
                walls.append({"material": str(rng.choice(INNER)), "thickness": 0.15,
                              "points": [[gap_at, y], [gap_at, y + side * depth], [x, y + side * depth], [x, y]]})
            elif rng.random() < 0.5:  # an inset door leaf
                walls.append({"material": "spruce", "thickness": 0.04,
                              "points": [[gap_at, y + side * 0.3], [x, y + side * 0.3]]})
    mid = width_m / 2
    drive = [[1.0, mid], [length_m - 1.0, mid], [1.0, mid + 0.05]]
    sensor, yaw_deg, sweep_deg = _random_sensor(rng)
    return {"version": 1, "name": f"corridor-{seed}",
            "description": f"corridor {material} {length_m:.1f} × {width_m:.1f} m, mount {yaw_deg:+.0f}°, "
                           f"sweep ±{sweep_deg:.0f}°",
            "walls": walls, "targets": [],
            "robot": {"trajectory": {"speed": 0.4, "turn_rate_deg_s": 30, "waypoints": drive}},
            "sensor": sensor, "ceiling": {"height_m": 3.0, "material": "concrete"}, "seed": seed}


SCENE_KINDS = {"rooms": random_scene, "corridors": random_corridor}


def scene_as_case(scene: dict, work: Path) -> Case:
    """The scene simulated at its sensor's rate (RATE_HZ), with its truth raster, as a report case."""
    path = work / f"{scene['name']}.yaml"
    path.write_text(yaml.safe_dump(scene, sort_keys=False))
    truth = scene_truth(path, resolution_m=RESOLUTION_M)
    ms = _simulate(_budgeted(scene, scene["sensor"].get("rate_hz", RATE_HZ)), work)
    return Case(scene["name"], "scene", ms, truth.grid, truth.trajectory[:, 1:3], {})


def score_seed(seed: int, variants: list[tuple[str, dict]], work: Path,
               drawn: dict[int, tuple] | None = None, kind: str = "rooms",
               sensor: dict[str, Any] | None = None) -> dict[str, Any]:
    """The thesis's and every variant's scores on one seed's scene of `kind`;
    with `drawn`, also keeps (scene, case, first variant's map) for the picture.
    `sensor`: overrides of the sensor's `config` entries, and `rate_hz`."""
    scene = SCENE_KINDS[kind](seed)
    for key, value in (sensor or {}).items():
        value = int(value) if isinstance(value, float) and value.is_integer() else value
        (scene["sensor"] if key == "rate_hz" else scene["sensor"]["config"])[key] = value
    case = scene_as_case(scene, work)
    row: dict[str, Any] = {"seed": seed, "scene": scene["description"],
                           "thesis": score_case(case, build_map(case.measurements, "thesis", {"arc": "exact"},
                                                                RESOLUTION_M))}
    for k, (name, params) in enumerate(variants):
        grid = build_map(case.measurements, "arc-carving", params, RESOLUTION_M)
        row[name] = score_case(case, grid)
        if drawn is not None and k == 0:
            drawn[seed] = (scene, case, grid)
    return row


def draw(drawn: dict[int, tuple], variant: str, out: Path) -> None:
    """One panel per seed: the map against the truth, cell by cell."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from map_errors import draw_errors

    fig, axes = plt.subplots(1, len(drawn), figsize=(6.5 * len(drawn), 6.0), squeeze=False)
    for ax, (seed, (scene, case, grid)) in zip(axes[0], sorted(drawn.items())):
        draw_errors(ax, case, grid, lw=0.4)
        for target in scene["targets"]:
            ax.plot(*target["position"], "m*", ms=7)
        score = score_case(case, grid)
        ax.set_title(f"seed {seed}: {scene['description']}\n{variant} wall F1 {score['f1']:.3f}, "
                     f"holes {score['hole_fraction'] * 100:.1f} %", fontsize=9)
    fig.suptitle("found (green), false (red), missed (dark blue) wall cells; grey: free; magenta: people", fontsize=10)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=70, bbox_inches="tight", format="png")


def summary(rows: list[dict], variants: list[tuple[str, dict]]) -> list[str]:
    thesis = np.array([r["thesis"]["f1"] for r in rows])
    target = np.minimum(thesis + 0.15, 0.90)
    lines = [f"thesis: mean F1 {thesis.mean():.3f}"]
    for name, _ in variants:
        f1 = np.array([r[name]["f1"] for r in rows])
        holes = np.array([r[name]["hole_fraction"] for r in rows])
        below = [r["seed"] for r, f, t in zip(rows, f1, target) if f < t]
        holey = [r["seed"] for r, h in zip(rows, holes) if h > HOLES_MAX]
        lines.append(f"{name}: mean F1 {f1.mean():.4f} (recall {np.mean([r[name]['recall'] for r in rows]):.3f}, "
                     f"precision {np.mean([r[name]['precision'] for r in rows]):.3f}); above the thesis "
                     f"{int((f1 > thesis).sum())}/{len(rows)}; below the target: {below or 'none'}; "
                     f"holes > 2 %: {holey or 'none'} (worst {holes.max() * 100:.1f} %)")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("variants", nargs="*", default=["default:"], help="NAME:KEY=VALUE,... of arc-carving")
    ap.add_argument("--seeds", default="1-40", help="scene seeds: 1-40 or 3,5")
    ap.add_argument("--kind", default="rooms", choices=sorted(SCENE_KINDS),
                    help="rooms (a loop round a room) or corridors (down a corridor and back)")
    ap.add_argument("--sensor", default="", help="KEY=VALUE,... over Table 4.1 (config keys, rate_hz), "
                    "e.g. pattern=triangle,samples=96")
    ap.add_argument("--json", type=Path, help="write the rows here")
    ap.add_argument("--draw", default="", help="seeds to draw (e.g. 1,12), with --picture")
    ap.add_argument("--picture", type=Path, help="PNG of the drawn seeds' maps")
    args = ap.parse_args()
    if bool(args.draw) != bool(args.picture):
        ap.error("--draw and --picture go together")
    to_draw = set(parse_seeds(args.draw)) if args.draw else set()
    drawn: dict[int, tuple] = {}
    variants = [parse_variant(v) for v in args.variants]
    sensor = parse_variant(f"sensor:{args.sensor}")[1]
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for seed in parse_seeds(args.seeds):
            t0 = time.perf_counter()
            row = score_seed(seed, variants, Path(work), drawn if seed in to_draw else None, args.kind, sensor)
            rows.append(row)
            cells = "  ".join(f"{n} {row[n]['f1']:.3f}" for n in ["thesis"] + [v for v, _ in variants])
            print(f"seed {seed:3d} {row['scene']:<42} {cells}  ({time.perf_counter() - t0:.0f} s)", flush=True)
    for line in summary(rows, variants):
        print(line)
    if args.json:
        write_text(args.json, json.dumps(rows, indent=1))
    if drawn:
        draw(drawn, variants[0][0], args.picture)
        print(f"{args.picture}: seeds {', '.join(str(s) for s in sorted(drawn))}")


if __name__ == "__main__":
    main()
