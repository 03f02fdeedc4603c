"""Records what radarmap produces, and compares two recordings: behaviour unchanged is shown, not believed.

    python scripts/behaviour_compare.py record DIR [--quick]
    python scripts/behaviour_compare.py compare BEFORE AFTER

`record` drives the installed `radarmap` command only (so it works across refactors that move modules):
- `simulate` of every thesis scene and of a CARMEN building (../shared/data, skipped where absent): the
  messages of each log, per topic, as SHA-256 digests (MCAP metadata such as the writer's version is not
  behaviour and is left out);
- `map` of each of those logs with every algorithm: every layer of map.npz, digested;
- `report`: scores.json without its timings;
- `characterize all --json`: the result without timings.
`compare` prints every difference and exits 1 if there is one.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

ALGORITHMS = ("arc-carving", "thesis", "bayes", "octomap")
THESIS_SCENES = ("atrium-generator", "atrium-stationary", "atrium-sweep", "corridor-e", "entrance-hall",
                 "inner-yard")
# Keys that measure the machine, not the software.
TIMING_KEYS = {"map_s", "sim_s", "elapsed_s", "wall_s", "seconds", "time_s", "runtime_s"}


def radarmap_cmd() -> list[str]:
    exe = shutil.which("radarmap", path=str(Path(sys.executable).parent)) or shutil.which("radarmap")
    if exe is None:
        sys.exit("behaviour_compare: the radarmap command is not installed (run ./dev setup)")
    return [exe]


def run(args: list[str], **kw) -> subprocess.CompletedProcess:
    print("+", " ".join(args), flush=True)
    done = subprocess.run(args, text=True, capture_output=True, **kw)
    if done.returncode != 0:
        sys.exit(f"behaviour_compare: {args[1]} failed ({done.returncode}):\n{done.stderr[-3000:]}")
    return done


def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


# A CARMEN drive's scene (in the log's run_info) names its trajectory.csv in a fresh temporary directory.
_VOLATILE = re.compile(rb"radarmap-carmen-[A-Za-z0-9_]{8}")


def mcap_digests(path: Path) -> dict[str, dict]:
    from mcap.reader import make_reader

    per_topic: dict[str, hashlib._Hash] = {}
    counts: dict[str, int] = {}
    with open(path, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            h = per_topic.setdefault(channel.topic, hashlib.sha256())
            h.update(message.log_time.to_bytes(8, "little"))
            h.update(_VOLATILE.sub(b"radarmap-carmen-XXXXXXXX", message.data))
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    return {t: {"messages": counts[t], "sha256": h.hexdigest()} for t, h in sorted(per_topic.items())}


def npz_digests(path: Path) -> dict[str, str]:
    with np.load(path) as z:
        return {k: digest(np.ascontiguousarray(z[k]).tobytes() + str(z[k].dtype).encode() + str(z[k].shape).encode())
                for k in sorted(z.files)}


def strip_timings(value):
    if isinstance(value, dict):
        return {k: strip_timings(v) for k, v in value.items() if k not in TIMING_KEYS and not k.endswith("_s_wall")}
    if isinstance(value, list):
        return [strip_timings(v) for v in value]
    return value


def shared_data() -> Path:
    return Path(os.environ.get("RADARMAP_SHARED_DATA", Path(__file__).resolve().parents[1] / ".." / "shared" / "data"))


def record(out: Path, quick: bool) -> None:
    cmd = radarmap_cmd()
    work = out / "work"
    work.mkdir(parents=True, exist_ok=True)
    result: dict = {"simulate": {}, "map": {}}
    scenes = Path(__file__).resolve().parents[1] / "python" / "radarmap" / "scenes" / "thesis"
    inputs = [(s, str(scenes / f"{s}.yaml"), ["--duration", "10" if quick else "30"]) for s in THESIS_SCENES]
    carmen = shared_data() / "carmen" / "intel-corrected.log.gz"
    if carmen.is_file():
        inputs.append(("carmen-intel", str(carmen), ["--duration", "20" if quick else "60"]))
    else:
        print(f"note: {carmen} absent, the CARMEN building is not recorded")
    for label, scene, extra in inputs:
        log = work / f"{label}.mcap"
        run(cmd + ["simulate", scene, "-o", str(log), *extra])
        result["simulate"][label] = mcap_digests(log)
        for algo in ALGORITHMS:
            map_dir = work / f"{label}-{algo}"
            run(cmd + ["map", str(log), "-o", str(map_dir), "--algorithm", algo])
            result["map"][f"{label}/{algo}"] = npz_digests(map_dir / "map.npz")
    report_dir = work / "report"
    run(cmd + ["report", "-o", str(report_dir)] + (["--quick"] if quick else []))
    result["report"] = strip_timings(json.loads((report_dir / "scores.json").read_text()))
    ch = run(cmd + ["characterize", "all", "--json", "--out", str(work / "characterize")]
             + (["--quick"] if quick else []))
    result["characterize"] = strip_timings(json.loads(ch.stdout.strip().splitlines()[-1]))
    (out / "behaviour.json").write_text(json.dumps(result, indent=1, sort_keys=True))
    shutil.rmtree(work, ignore_errors=True)
    print(f"recorded {out / 'behaviour.json'}")


def differences(a, b, where: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a:
                out.append(f"{where}/{k}: only after")
            elif k not in b:
                out.append(f"{where}/{k}: only before")
            else:
                out += differences(a[k], b[k], f"{where}/{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: {len(a)} entries before, {len(b)} after"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{where}[{i}]")]
    return [] if a == b else [f"{where}: {a!r} before, {b!r} after"]


def compare(before: Path, after: Path) -> int:
    a = json.loads((before / "behaviour.json").read_text())
    b = json.loads((after / "behaviour.json").read_text())
    diffs = differences(a, b)
    for d in diffs:
        print(d)
    n_maps = len(a.get("map", {}))
    n_logs = len(a.get("simulate", {}))
    print(f"{len(diffs)} differences ({n_logs} simulated logs, {n_maps} maps, report and characterize compared)")
    return 1 if diffs else 0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="verb", required=True)
    r = sub.add_parser("record")
    r.add_argument("dir", type=Path)
    r.add_argument("--quick", action="store_true", help="shorter drives, the quick report and characterize")
    c = sub.add_parser("compare")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    args = p.parse_args()
    if args.verb == "record":
        record(args.dir, args.quick)
    else:
        sys.exit(compare(args.before, args.after))


if __name__ == "__main__":
    main()
