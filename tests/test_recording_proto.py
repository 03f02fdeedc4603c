"""The committed protobuf modules are what scripts/gen_proto.sh makes of proto/."""

import filecmp
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GEN = ROOT / "python" / "radarmap" / "proto_gen"


def test_committed_proto_modules_match_the_proto_files(tmp_path):
    pytest.importorskip("grpc_tools")
    env = dict(os.environ, PYTHON=sys.executable)
    subprocess.run(["bash", str(ROOT / "scripts" / "gen_proto.sh"), str(tmp_path)], check=True, env=env)
    fresh = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file())
    assert fresh, "gen_proto.sh produced nothing"
    stale = [str(p) for p in fresh if not (GEN / p).is_file() or not filecmp.cmp(tmp_path / p, GEN / p, shallow=False)]
    assert not stale, f"regenerate with scripts/gen_proto.sh and commit: {stale}"
    # Every .proto under proto/ has a module.
    for proto in (ROOT / "proto").rglob("*.proto"):
        rel = proto.relative_to(ROOT / "proto").with_suffix("")
        assert (GEN / rel.parent / f"{rel.name}_pb2.py").is_file(), proto


def test_generated_messages_import_and_round_trip():
    from radarmap.proto_gen.radarmap.v1 import messages_pb2 as pb

    m = pb.RangeProfile(n_bins=3, range_bin_m=0.2, header=pb.FrameHeader(seq=7, t_s=1.5))
    back = pb.RangeProfile.FromString(m.SerializeToString())
    assert back == m and back.header.seq == 7
