"""`radarmap map`: end to end with an in-memory source (and the real CLI wiring)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from radarmap.measurement import LaserScan, Pose2D
from radarmap.pipeline.map import load_map_config, run_map
from test_map_helpers import MemorySource, measurement
from typer.testing import CliRunner


def _records():
    recs = []
    for i in range(60):
        recs.append(measurement(0.05 * i, 0.0, math.pi / 2, targets_m=[3.0], seed=i, t_s=0.1 * i))
        if i % 10 == 0:
            recs.append(LaserScan(0.1 * i + 0.01, Pose2D(0.05 * i, 0.0, 0.0), -math.pi / 2, math.pi / 90,
                                  np.full(91, 3.0), 30.0))
    return recs


@pytest.mark.parametrize("algorithm", ["thesis", "bayes"])
def test_run_map_writes_everything(tmp_path, algorithm):
    s = run_map(MemorySource(_records()), tmp_path, algorithm=algorithm, params={"arc": "line"}, progress=False)
    for name in ("map.yaml", "map.pgm", "map.png", "map.npz", "config.yaml"):
        assert (tmp_path / name).exists(), name
    assert s["integrated"] == 60 and s["records"] == 66
    cfg = yaml.safe_load((tmp_path / "config.yaml").read_text())
    assert cfg["mapper"]["algorithm"] == algorithm and cfg["mapper"]["params"]["arc"] == "line"
    # The written config reads back as a config.
    again = load_map_config(tmp_path / "config.yaml")
    assert again["params"] == cfg["mapper"]["params"]
    from radarmap.sinks import read_map

    m = read_map(tmp_path)
    row, col = m.cell_of(1.5, 3.0)
    assert m.known[row, col] and m.occupancy[row, col] > 0.5


def test_the_default_config_writes_its_flags_as_booleans_and_reads_back_the_same(tmp_path):
    s = run_map(MemorySource(_records()), tmp_path, params={"thin_crowded_looks": False}, progress=False)
    assert s["integrated"] == 60
    cfg = yaml.safe_load((tmp_path / "config.yaml").read_text())
    params = cfg["mapper"]["params"]
    assert cfg["mapper"]["algorithm"] == "arc-carving"
    assert params["share_by_belief"] is True and params["thin_crowded_looks"] is False and params["thin"] is True
    again = load_map_config(tmp_path / "config.yaml")
    assert again["params"] == params
    from radarmap.mapping import Mapper

    assert Mapper(0.05, **again["params"]).params == params


def test_cli_map_uses_open_source(tmp_path, monkeypatch):
    from radarmap import cli

    log = tmp_path / "fake.log"
    log.write_text("x")
    import radarmap.sources as sources

    monkeypatch.setattr(sources, "open_source", lambda p, **kw: MemorySource(_records()))
    res = CliRunner().invoke(cli.app, ["map", str(log), "-o", str(tmp_path / "out"), "--quiet",
                                       "--resolution", "0.1"])
    assert res.exit_code == 0, res.output
    assert "60 measurements integrated" in " ".join(res.output.split())
    cfg = yaml.safe_load((tmp_path / "out" / "config.yaml").read_text())
    assert cfg["mapper"]["resolution_m"] == 0.1 and cfg["input"] == str(log)
    # the default algorithm, named with every parameter it used
    from radarmap.mapping import default_params

    assert cfg["mapper"]["algorithm"] == "arc-carving"
    assert set(cfg["mapper"]["params"]) == set(default_params("arc-carving"))
    assert (tmp_path / "out" / "walls.geojson").is_file()
    # --arc belongs to the thesis/bayes mappers
    res = CliRunner().invoke(cli.app, ["map", str(log), "-o", str(tmp_path / "o2"), "--arc", "exact", "--quiet"])
    assert res.exit_code != 0 and "--arc" in str(res.exception)
    assert not (tmp_path / "o2").exists()


def test_cli_rejects_unknown_algorithm(tmp_path):
    from radarmap import cli
    from radarmap.errors import InputError

    res = CliRunner().invoke(cli.app, ["map", str(tmp_path), "-o", str(tmp_path / "o"), "--algorithm", "slam"])
    assert res.exit_code != 0
    assert isinstance(res.exception, InputError) and "thesis, bayes, octomap" in str(res.exception)


def test_bad_config_field_is_named(tmp_path):
    from radarmap.errors import InputError

    p = tmp_path / "c.yaml"
    p.write_text("mapper: {algorithm: thesis, resolutoin_m: 0.1}\n")
    with pytest.raises(InputError, match="resolutoin_m"):
        load_map_config(p)
