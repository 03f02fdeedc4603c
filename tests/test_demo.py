"""`radarmap demo`: the main job writes every promised file and a map that finds the walls."""

import subprocess
import sys

import pytest
from radarmap.sinks.mapfiles import read_map


def test_demo_writes_the_map_files_picture_and_report(tmp_path):
    out = tmp_path / "demo"
    p = subprocess.run([sys.executable, "-m", "radarmap.cli", "demo", "-o", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    for name in ("map.yaml", "map.pgm", "map.png", "map.npz", "config.yaml", "run.mcap", "report.md",
                 "map_vs_scene.png", "trajectory.csv"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    report = (out / "report.md").read_text()
    assert "| measurements |" in report and "| recall |" in report
    m = read_map(out / "map.npz")
    # The room's walls (x = 0…10 m, y = 0…7 m) are occupied, the open floor inside is free.
    assert m.known.sum() > 1000

    def p_at(x_m, y_m):
        row, col = m.cell_of(x_m, y_m)
        return float(m.occupancy[row, col]) if m.known[row, col] else 0.5

    def max_near(x_m, y_m, r_m=0.3):
        return max(p_at(x_m + dx, y_m + dy) for dx in (-r_m, 0, r_m) for dy in (-r_m, 0, r_m))

    assert p_at(4.0, 4.5) < 0.196 and p_at(6.5, 2.5) < 0.196
    assert max_near(4.0, 7.0) > 0.65 and max_near(4.0, 0.0) > 0.65
    recall = float(next(line for line in report.splitlines() if line.startswith("| recall |")).split("|")[2])
    assert recall > 0.4

    # `radarmap eval DIR --truth indoor` finds the trajectory.csv in the map
    # directory, and the demo's truth poses are the scene's path.
    from radarmap.commands.eval import evaluate_files

    scores = evaluate_files(out, "indoor")
    assert scores["trajectory_metrics"] is not None, scores["trajectory_note"]
    assert scores["trajectory_metrics"]["ate_rms_m"] < 0.01
    # Moved by its (near-identity) rigid alignment, the map scores as it is.
    assert scores["aligned"]["f1"] == pytest.approx(scores["f1"], abs=0.02)
