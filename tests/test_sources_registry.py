import struct

import pytest
from radarmap.errors import InputError
from radarmap.sources import Source, open_source, register_source
from radarmap.sources.base import _REGISTRY
from radarmap.sources.mcap import MCAP_MAGIC, mcap_profile


def _fake_mcap(path, profile):
    p = profile.encode()
    body = struct.pack("<I", len(p)) + p + struct.pack("<I", 0)
    path.write_bytes(MCAP_MAGIC + b"\x01" + struct.pack("<Q", len(body)) + body)
    return path


def test_unknown_and_missing(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        open_source(tmp_path / "nope.log")
    f = tmp_path / "x.txt"
    f.write_text("hello")
    with pytest.raises(InputError, match=r"x\.txt: no source recognises this file"):
        open_source(f)
    with pytest.raises(InputError, match="source kind 'zzz': unknown"):
        open_source(f, kind="zzz")


def test_register_custom_source(tmp_path):
    class Csv(Source):
        kind = "test-csv"
        extensions = (".csvx",)

        @classmethod
        def can_open(cls, path):
            return path.suffix == ".csvx"

        def measurements(self):
            yield from ()

    register_source(Csv)
    try:
        f = tmp_path / "a.csvx"
        f.write_text("")
        src = open_source(f, answer=42)
        assert isinstance(src, Csv) and src.options == {"answer": 42}
        assert src.metadata["kind"] == "test-csv"
    finally:
        _REGISTRY.remove(Csv)


def test_mcap_sniffing(tmp_path):
    assert mcap_profile(_fake_mcap(tmp_path / "a.mcap", "ros2")) == "ros2"
    assert mcap_profile(_fake_mcap(tmp_path / "b.mcap", "")) == ""
    notmcap = tmp_path / "c.mcap"
    notmcap.write_bytes(b"not an mcap")
    assert mcap_profile(notmcap) is None
