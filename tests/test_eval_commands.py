"""`radarmap truth`, `radarmap eval` and `radarmap report` end to end."""

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml
from radarmap.cli import app
from radarmap.eval.scene_truth import scene_truth
from radarmap.sinks.mapfiles import read_map_server, write_map_server
from typer.testing import CliRunner

runner = CliRunner()


def _last_json(output: str) -> dict:
    return json.loads(output.strip().splitlines()[-1])


def _write(grid, out_dir, p=None, known=None):
    return write_map_server(out_dir / "map", grid.p if p is None else p, grid.origin_xy_m, grid.resolution_m,
                            grid.known if known is None else known)


def test_eval_perfect_and_empty_map(tmp_path):
    st = scene_truth("entrance-hall")
    perfect = _write(st.grid, tmp_path / "perfect")
    r = runner.invoke(app, ["eval", str(perfect), "--truth", "entrance-hall", "--json"])
    assert r.exit_code == 0, r.output
    s = _last_json(r.output)
    assert s["recall"] == 1.0 and s["holes"] == 0 and s["precision"] == 1.0
    assert s["trajectory_from"] == "truth" and s["near_m"] == 8.0
    # an empty map: everything free where the truth knows anything
    empty = _write(st.grid, tmp_path / "empty", p=np.zeros(st.grid.shape), known=np.ones(st.grid.shape, bool))
    r = runner.invoke(app, ["eval", str(empty), "--truth", "entrance-hall", "--json"])
    s = _last_json(r.output)
    assert s["recall"] == 0.0 and s["holes"] == s["n_truth_occupied"] > 0


def test_eval_scene_file_and_errors(tmp_path):
    from radarmap.scenes import thesis_scene_path

    st = scene_truth("corridor-e")
    m = _write(st.grid, tmp_path)
    r = runner.invoke(app, ["eval", str(m), "--truth", str(thesis_scene_path("corridor-e")), "--tol", "0.2"])
    assert r.exit_code == 0, r.output
    assert "recall 1.000" in r.output and _last_json(r.output)["tol_m"] == 0.2
    r = runner.invoke(app, ["eval", str(m), "--truth", str(tmp_path / "nope.yaml")])
    assert r.exit_code != 0


def test_truth_on_intel(tmp_path, shared_data):
    log = shared_data("carmen", "intel-corrected.log.gz")
    r = runner.invoke(app, ["truth", str(log), "-o", str(tmp_path)])
    assert r.exit_code == 0, r.output
    names = {p.name for p in tmp_path.iterdir()}
    assert {"map.yaml", "map.pgm", "truth.png", "scene.yaml", "trajectory.csv"} <= names
    assert not any(n.startswith(".truth-") or n.endswith(".tmp") for n in names)
    meta = yaml.safe_load((tmp_path / "map.yaml").read_text())
    assert meta["resolution"] == 0.1 and meta["negate"] == 0 and meta["occupied_thresh"] == 0.65
    m = read_map_server(tmp_path / "map.yaml")
    occ = m.known & (m.occupancy >= 0.65)
    assert 7000 < occ.sum() < 7700 and m.known.sum() > 50000
    scene = yaml.safe_load((tmp_path / "scene.yaml").read_text())
    assert len(scene["walls"]) > 200 and scene["sensor"]["mount"]["yaw_deg"] == 90
    assert "source" not in scene
    rows = np.loadtxt(tmp_path / "trajectory.csv", delimiter=",", skiprows=1)
    assert rows[0, 0] == 0.0 and np.all(np.diff(rows[:, 0]) > 0)
    # the truth map scores perfectly against the log it came from
    r = runner.invoke(app, ["eval", str(tmp_path / "map.yaml"), "--truth", str(log), "--json"])
    s = _last_json(r.output)
    assert s["recall"] > 0.99 and s["holes"] == 0
    sim = pytest.importorskip("radarmap.sim", reason="radarmap.sim not available yet")
    assert sim.load_scene(tmp_path / "scene.yaml") is not None


def test_carmen_scene_for_the_simulator(tmp_path, shared_data):
    from radarmap.pipeline.carmen_scene import carmen_scene

    log = shared_data("carmen", "intel-corrected.log.gz")
    s = carmen_scene(log, sweep_deg=70, mount_yaw_deg=90, rate_hz=5, out_dir=tmp_path, max_duration_s=60)
    assert s["sensor"]["sweep"]["amplitude_deg"] == 70 and s["sensor"]["rate_hz"] == 5
    assert "source" not in s and s["robot"]["trajectory"]["file"].endswith("trajectory.csv")
    rows = np.loadtxt(s["robot"]["trajectory"]["file"], delimiter=",", skiprows=1)
    assert rows[-1, 0] <= 60
    sim = pytest.importorskip("radarmap.sim", reason="radarmap.sim not available yet")
    assert sim.load_scene(s) is not None


def test_report_oxford_only(tmp_path, shared_data):
    """Quick variant: only the real-radar case (no simulator needed)."""
    from radarmap.pipeline.report import Budget, algorithms, run_report

    shared_data("oxford-radar-tiny")
    budget = Budget(scene_rate_hz=1, carmen_rate_hz=0.2, carmen_max_s=30, oxford_scans=2, scenes=(), carmen=())
    path = run_report(tmp_path, budget=budget, progress=False)
    text = path.read_text()
    assert "| case | algorithm |" in text
    for label, _, _ in algorithms():
        assert f"| oxford-radar | {label} |" in text
    assert (tmp_path / "oxford-radar.png").stat().st_size > 20000
    # radar odometry of the same scans against the ground truth (radarmap.slam.spinning)
    assert "### oxford-radar: radar odometry (poses slam)" in text and "on 2 scans" in text
    assert (tmp_path / "oxford-radar-odometry" / "odometry.png").is_file()


def test_report_maps_a_carmen_drive_on_truth_odometry_and_slam_poses(tmp_path, shared_data):
    """The poses section: the default map on three trajectories, side by side."""
    import json

    from radarmap.pipeline.report import Budget, run_report

    shared_data("carmen", "aces-corrected.log.gz")
    budget = Budget(scene_rate_hz=1, carmen_rate_hz=2.0, carmen_max_s=120, oxford_scans=1, scenes=(), carmen=("aces",))
    text = run_report(tmp_path, budget=budget, progress=False).read_text()
    assert "#### aces-corrected: truth, odometry and slam poses" in text
    fig = json.loads((tmp_path / "aces-corrected-poses.json").read_text())
    rows = {r["poses"]: r for r in fig["rows"]}
    assert list(rows) == ["truth", "odometry", "slam"]
    assert rows["truth"]["ate_rms_m"] < 1e-6 < rows["odometry"]["ate_rms_m"]
    assert all(np.isfinite(r["ate_rms_m"]) and 0.0 <= r["f1"] <= 1.0 for r in rows.values())
    # On the truth poses the alignment is the identity: the aligned map is the map.
    assert rows["truth"]["f1_aligned"] == pytest.approx(rows["truth"]["f1"], abs=1e-9)
    assert "| F1 aligned |" in text
    # The table's drive with a sweeping sensor (the SLAM's): its own truth-pose map, which finds walls.
    from radarmap.pipeline.report.poses import SWEEP_DEG

    assert f"sweeping ±{SWEEP_DEG:g}° about side-facing" in text
    assert rows["truth"]["f1"] > 0.1 and rows["truth"]["recall"] > 0.05
    assert (tmp_path / "aces-corrected-poses.png").stat().st_size > 20000
    # One Oxford scan is too few for radar odometry: a note, and the report still stands.
    from conftest import shared_data_dir

    if (shared_data_dir() / "oxford-radar-tiny").is_dir():
        assert "oxford-radar: radar odometry skipped" in text and "| oxford-radar | arc-carving |" in text


@pytest.mark.slow
def test_report_quick_end_to_end(tmp_path):
    pytest.importorskip("radarmap.sim", reason="radarmap.sim not available yet")
    r = subprocess.run([sys.executable, "-m", "radarmap.cli", "report", "-o", str(tmp_path), "--quick"],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    text = (tmp_path / "report.md").read_text()
    from radarmap.pipeline.report import algorithms

    for label, _, _ in algorithms():
        assert f"| {label} |" in text
    assert "| entrance-hall | thesis |" in text and "| atrium-sweep | bayes |" in text
    assert (tmp_path / "entrance-hall.png").is_file()


def test_report_claims_show_a_near_miss_as_a_miss_and_no_false_line_of_sight_ceiling():
    from radarmap.pipeline.report.claims import default_claims

    def rows(recall: float) -> list[dict]:
        return [{"case": "atrium", "kind": "scene", "algorithm": "arc-carving", "f1": 0.83729, "recall": recall,
                 "visible_recall": 0.606, "hole_fraction": 0.0},
                {"case": "atrium", "kind": "scene", "algorithm": "thesis", "f1": 0.68734}]

    claim = default_claims(rows(0.74))[0]
    assert "does not hold" in claim and "0.83729 vs thesis 0.687 (needs 0.83734" in claim, claim
    # The map found more walls than the beams had line of sight to (through glass): no ceiling.
    assert "line of sight" not in claim
    assert "a perfect map of those scores 0.755" in default_claims(rows(0.55))[0]
