"""Tile-parallel mapping on a real Dask LocalCluster (issue 14): the map of every
tile-exact algorithm equals the single process's bit for bit, on a simulated
drive through a CARMEN building and on the Oxford radar scans, with 1 and 2
workers, and when a worker is killed mid-run."""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import pytest
from radarmap.errors import InputError
from radarmap.mapping import Mapper
from radarmap.mapping import tiling as tl
from radarmap.pipeline.map import open_map_source, run_map
from radarmap.pipeline.parallel_map import dask_client, run_map_parallel
from radarmap.pipeline.simulate import simulate

SUMMARY_KEYS = ("records", "measurements", "integrated", "skipped", "cells_updated", "shape", "origin_xy_m",
                "known_cells")


@pytest.fixture(scope="module")
def client2():
    with dask_client(workers=2) as c:
        yield c


@pytest.fixture(scope="module")
def carmen_drive(tmp_path_factory):
    """≈ 1000 measurements of a radar sweeping ±70° on the Intel lab's corrected trajectory."""
    from conftest import shared_data_path

    out = tmp_path_factory.mktemp("drive") / "intel.mcap"
    simulate(str(shared_data_path("carmen", "intel-corrected.log.gz")), out, duration_s=10.0, write_raw=False,
             sweep_deg=70.0, rate_hz=100.0)
    return out


def _npz(path):
    with np.load(path / "map.npz") as z:
        return {k: z[k] for k in z.files}


def _assert_same_map(single, parallel, s1, s2):
    a, b = _npz(single), _npz(parallel)
    assert sorted(a) == sorted(b)
    layers = [k for k in a if k.startswith("layer_")]
    assert len(layers) >= 7
    for k in a:
        assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]), k
    for k in SUMMARY_KEYS:
        assert s1[k] == s2[k], k


@pytest.mark.parametrize("algorithm", ["thesis", "bayes"])
def test_carmen_drive_maps_identically_on_two_workers(client2, carmen_drive, tmp_path, algorithm):
    s1 = run_map(open_map_source(carmen_drive), tmp_path / "one", algorithm, 0.05, progress=False)
    # Units of one tile (3.2 m): beams of up to 29 m cross many unit borders.
    s2 = run_map_parallel(carmen_drive, tmp_path / "two", client2, algorithm, 0.05, unit_tiles=1, progress=False)
    _assert_same_map(tmp_path / "one", tmp_path / "two", s1, s2)
    par = s2["parallel"]
    assert par["units"] > 10 and par["replication"] > 1.5  # the borders really were crossed
    assert (tmp_path / "two" / "map.png").stat().st_size > 0
    assert not list((tmp_path / "two").glob(".radarmap-shards-*"))  # scratch removed


@pytest.mark.slow
def test_oxford_scans_map_identically_on_two_workers(client2, shared_data, tmp_path):
    log = shared_data("oxford-radar-tiny")
    for algorithm in ("thesis", "bayes"):
        s1 = run_map(open_map_source(log), tmp_path / f"one-{algorithm}", algorithm, 0.5, progress=False)
        # Units of 2 tiles (64 m at 50 cm) under beams that reach ≈ 50 m; 3 parts of 11 scans.
        s2 = run_map_parallel(log, tmp_path / f"two-{algorithm}", client2, algorithm, 0.5, unit_tiles=2,
                              parts=3, progress=False)
        _assert_same_map(tmp_path / f"one-{algorithm}", tmp_path / f"two-{algorithm}", s1, s2)
        assert s2["parallel"]["units"] >= 2 and s2["parallel"]["replication"] > 1.2
    with dask_client(workers=1) as client1:  # --workers 1: one worker does every part and unit
        s3 = run_map_parallel(log, tmp_path / "w1", client1, "bayes", 0.5, unit_tiles=2, progress=False)
    _assert_same_map(tmp_path / "one-bayes", tmp_path / "w1", s1, s3)


def test_a_pose_the_chunk_index_cannot_place_sends_every_part_back_for_the_whole_track(client2, tmp_path):
    """One odometry pose logged long after its stamp: the part holding it says so, the
    parts run again on the whole pose track, and the map is still the single process's."""
    from test_mcap_parts import write_late_pose_log

    log = tmp_path / "late.mcap"
    write_late_pose_log(log)
    s1 = run_map(open_map_source(log, poses="odometry"), tmp_path / "one", "thesis", 0.05, progress=False)
    s2 = run_map_parallel(log, tmp_path / "two", client2, "thesis", 0.05, poses="odometry", unit_tiles=1, parts=3,
                          progress=False)
    _assert_same_map(tmp_path / "one", tmp_path / "two", s1, s2)
    assert (tmp_path / "one" / "trajectory.csv").read_bytes() == (tmp_path / "two" / "trajectory.csv").read_bytes()


def test_a_picture_lost_with_its_worker_is_drawn_by_the_driver(client2, carmen_drive, tmp_path, monkeypatch):
    import radarmap.pipeline.parallel_map as pm

    real = pm.write_map_png

    def fails_on_workers(outdir, m, walls=None):
        from distributed import get_worker

        try:
            get_worker()
        except ValueError:  # not on a worker: the driver's second attempt
            return real(outdir, m, walls)
        raise RuntimeError("the worker holding the map died")

    monkeypatch.setattr(pm, "write_map_png", fails_on_workers)
    run_map(open_map_source(carmen_drive), tmp_path / "one", "thesis", 0.05, progress=False)
    s2 = run_map_parallel(carmen_drive, tmp_path / "two", client2, "thesis", 0.05, progress=False)
    assert s2["paths"]["png"] == tmp_path / "two" / "map.png"
    assert (tmp_path / "two" / "map.png").read_bytes() == (tmp_path / "one" / "map.png").read_bytes()


def test_cli_workers_1_and_2_write_the_single_process_map(carmen_drive, tmp_path):
    from radarmap.cli import app
    from typer.testing import CliRunner

    runner = CliRunner()
    outs = {}
    for flag in ([], ["--workers", "1"], ["--workers", "2"]):
        out = tmp_path / ("w" + (flag[1] if flag else "0"))
        r = runner.invoke(app, ["map", str(carmen_drive), "-o", str(out), "--algorithm", "thesis", "--quiet", *flag])
        assert r.exit_code == 0, r.output
        outs[out.name] = _npz(out)
    for name in ("w1", "w2"):
        for k, v in outs["w0"].items():
            assert np.array_equal(v, outs[name][k]), (name, k)


@pytest.mark.slow
def test_a_worker_killed_mid_run_is_retried_and_the_map_is_identical(carmen_drive, tmp_path):
    s1 = run_map(open_map_source(carmen_drive), tmp_path / "one", "thesis", 0.05, progress=False)
    killed = []
    with dask_client(workers=2) as client:
        def kill_one_busy_worker() -> None:
            # Kill the process of a worker while it is running one of our tasks.
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and not killed:
                busy = {w: ts for w, ts in client.processing().items() if ts}
                if busy:
                    addr = next(iter(busy))
                    pid = client.run(os.getpid, workers=[addr])[addr]
                    os.kill(pid, signal.SIGKILL)
                    killed.append((addr, busy[addr][0]))
                    return
                time.sleep(0.02)

        t = threading.Thread(target=kill_one_busy_worker)
        t.start()
        s2 = run_map_parallel(carmen_drive, tmp_path / "two", client, "thesis", 0.05, unit_tiles=2, parts=4,
                              progress=False)
        t.join()
    assert killed, "no worker was busy to be killed"
    _assert_same_map(tmp_path / "one", tmp_path / "two", s1, s2)


def test_arc_carving_with_workers_is_refused_with_the_reason(carmen_drive, tmp_path):
    from radarmap.cli import app
    from typer.testing import CliRunner

    r = CliRunner().invoke(app, ["map", str(carmen_drive), "-o", str(tmp_path / "m"), "--workers", "2"])
    assert r.exit_code != 0
    msg = str(r.exception) + r.output
    assert "arc-carving" in msg and "whole arc" in msg and "thesis or bayes" in msg
    assert not (tmp_path / "m").exists()


def test_a_failing_unit_fails_the_run_naming_unit_and_record(client2, carmen_drive, tmp_path, monkeypatch):
    """A unit whose data the mapper refuses: the run fails with one InputError naming
    the unit and the record; no map file is written, the scratch shards are gone."""
    from radarmap.pipeline import tile_tasks

    # Every shard's profiles lose a bin: a length mismatch the batch mapper refuses.
    original = tile_tasks._write_shard

    def corrupt(path, arrays):
        for k in list(arrays):
            if k.startswith("profile_"):
                arrays[k] = arrays[k][:, :-1]
        original(path, arrays)

    monkeypatch.setattr(tile_tasks, "_write_shard", corrupt)
    with dask_client(workers=1, processes=False) as client:
        with pytest.raises(InputError, match=r"unit \(-?\d+, -?\d+\).*part 0, record \d+"):
            run_map_parallel(carmen_drive, tmp_path / "m", client, "thesis", 0.05, progress=False)
    assert not list((tmp_path / "m").glob("map.*"))
    assert not list((tmp_path / "m").glob(".radarmap-shards-*"))


def test_footprint_contains_every_cell_a_beam_updates():
    """Beams in every direction, both arc modes: the cells a mapper updates lie in
    the measurement's footprint box (the routing is conservative)."""
    rng = np.random.default_rng(3)
    range_m = 0.2 * np.arange(145)
    for arc in ("exact", "line"):
        for _ in range(40):
            xyz = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), 0.3])
            bearing, width = rng.uniform(-4, 4), rng.uniform(0.05, 1.5)
            prof = np.full(145, 0.01, dtype=np.float32)  # no target: free out to r_max
            m = Mapper(0.05, "thesis", arc=arc)
            m.integrate_arrays(xyz, bearing, width, range_m, prof)
            known = m.layers()["known"]
            rows, cols = np.nonzero(known)
            col0 = round(m.origin_xy_m[0] / 0.05)
            row0 = round(m.origin_xy_m[1] / 0.05)
            radius = tl.footprint_radius_m(np.array([range_m[-1]]), 0.05, 0.05, np.array([width]), line=arc == "line")
            valid, box = tl.footprint_boxes(xyz[None], np.array([bearing]), np.array([width]), radius, 0.05)
            assert valid[0]
            c0, r0, c1, r1 = box[0, 0]
            assert cols.size > 100
            assert (cols + col0).min() >= c0 and (cols + col0).max() <= c1
            assert (rows + row0).min() >= r0 and (rows + row0).max() <= r1
            # The radial bands' boxes together cover every visited cell too.
            _, bands = tl.footprint_boxes(xyz[None], np.array([bearing]), np.array([width]), radius, 0.05, pieces=4)
            cc, rr = cols + col0, rows + row0
            inside = np.zeros(cc.size, dtype=bool)
            for b0, b1, b2, b3 in bands[0]:
                inside |= (cc >= b0) & (cc <= b2) & (rr >= b1) & (rr <= b3)
            assert inside.all()


def test_route_sends_each_measurement_once_to_every_unit_one_of_its_boxes_meets():
    """Against the plain definition: unit (c, r) gets measurement i when one of i's
    boxes overlaps the unit's cells, negative cells and invalid rows included."""
    rng = np.random.default_rng(5)
    n, unit = 300, 64
    lo = rng.integers(-400, 400, size=(n, 3, 2))
    boxes = np.concatenate([lo, lo + rng.integers(0, 150, size=(n, 3, 2))], axis=2)
    valid = rng.random(n) > 0.1
    expected: dict[tuple[int, int], set[int]] = {}
    for i in np.flatnonzero(valid):
        for c0, r0, c1, r1 in boxes[i]:
            for uc in range(c0 // unit, c1 // unit + 1):
                for ur in range(r0 // unit, r1 // unit + 1):
                    expected.setdefault((uc, ur), set()).add(int(i))
    routes = tl.route(valid, boxes, unit)
    assert set(routes) == set(expected)
    for key, rows in routes.items():
        assert rows.tolist() == sorted(expected[key]), key  # ascending, once each
