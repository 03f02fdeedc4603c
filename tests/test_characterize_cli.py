"""`radarmap characterize` command: JSON last line, plots, report, errors."""

import json

from radarmap.cli import app
from typer.testing import CliRunner


def test_single_experiment_json_and_plot(tmp_path):
    res = CliRunner().invoke(app, ["characterize", "interference", "--quick", "--json", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output.strip().splitlines()[-1])
    assert 6 <= out["period_mm"] <= 7
    assert (tmp_path / "interference.png").stat().st_size > 10_000


def test_all_writes_report_with_every_plot(tmp_path):
    res = CliRunner().invoke(app, ["characterize", "all", "--quick", "--json", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output.strip().splitlines()[-1])
    assert set(out) == {"beam", "range-accuracy", "materials", "incidence", "interference", "multipath", "doppler"}
    report = (tmp_path / "report.md").read_text()
    assert "| beam | beamwidth_deg |" in report and "materials | glass.transmittance_db" in report
    for png in ("beam_cartesian.png", "beam_polar.png", "range_waterfall_288.png", "materials.png", "incidence.png", "multipath.png", "doppler.png"):
        assert png in report and (tmp_path / png).is_file()


def test_config_overrides_and_errors(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("seed: 3\npropagation: {sensor_reflection_coefficient: 0.3}\n")
    res = CliRunner().invoke(app, ["characterize", "doppler", "--quick", "--json", "--config", str(cfg)])
    assert res.exit_code == 0, res.output
    bad = CliRunner().invoke(app, ["characterize", "nope"])
    assert bad.exit_code != 0
    cfg.write_text("colour: red\n")
    res = CliRunner().invoke(app, ["characterize", "doppler", "--quick", "--config", str(cfg)])
    assert res.exit_code != 0
