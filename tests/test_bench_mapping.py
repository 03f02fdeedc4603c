"""`radarmap bench --json --quick --only mapping` prints the mapper keys as positive numbers (never asserts speed)."""

import json
import math
import subprocess
import sys
from pathlib import Path

RADARMAP = Path(sys.executable).with_name("radarmap")

MAPPING_KEYS = {
    "map_measurements_per_s_indoor",
    "map_measurements_per_s_open",
    "map_cell_updates_per_s",
    "bytes_per_cell_update",
    "copy_bandwidth_bytes_per_s",
    "map_bandwidth_fraction",
    "map_realtime_ratio_indoor",
    "map_realtime_ratio_open",
    "bayes_measurements_per_s",
    # The default algorithm (arc-carving) end to end from the raw IF.
    "map_measurements_per_s_default_indoor",
    "map_measurements_per_s_default_open",
    "map_realtime_ratio_default_indoor",
    "map_realtime_ratio_default_open",
    "map_default_over_thesis_indoor",
}


def test_bench_mapping_prints_its_keys_with_positive_numbers():
    cmd = [str(RADARMAP)] if RADARMAP.exists() else [sys.executable, "-m", "radarmap.cli"]
    out = subprocess.run([*cmd, "bench", "--json", "--quick", "--only", "mapping"], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert MAPPING_KEYS <= set(result)
    for k in MAPPING_KEYS:
        v = result[k]
        assert isinstance(v, (int, float)) and math.isfinite(v) and v > 0, (k, v)
    realtime = result["realtime_measurements_per_s"]
    over = result["map_default_over_thesis_indoor"]
    assert math.isclose(over, result["map_measurements_per_s_default_indoor"] / result["map_measurements_per_s_indoor"],
                        rel_tol=1e-9)
    for scene in ("indoor", "open"):
        ratio = result[f"map_realtime_ratio_default_{scene}"]
        assert math.isclose(ratio, result[f"map_measurements_per_s_default_{scene}"] / realtime, rel_tol=1e-9)
    # octomap: a rate when pyoctomap is installed, else null with a note.
    oct_rate = result["octomap_measurements_per_s"]
    if oct_rate is None:
        assert result["octomap_note"]
    else:
        assert isinstance(oct_rate, (int, float)) and math.isfinite(oct_rate) and oct_rate > 0
