"""Client library of the radarmap sensor server (gRPC `radarmap.v1.RadarSensor`).

    from radarmap.client import RadarClient

    with RadarClient("127.0.0.1:50051") as c:
        c.set_config(samples=384)               # InputError naming the field if invalid
        (frame,) = c.measure()                  # one measurement, raw and profile
        for f in c.stream("profile"):           # continuous; numpy-backed frames
            print(f.seq, f.t_s, f.pan_rad, f.range_m[f.profile.argmax()])

Frames never arrive out of order; a gap in `seq` means the server dropped
frames for this client because it did not keep up, and `client_dropped_total`
counts them exactly. `stream(..., reconnect=True)` reconnects with exponential
backoff when the server goes away and carries on (a reconnect shows as a gap).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Iterator

import grpc
import numpy as np

from radarmap.errors import InputError, RadarmapError
from radarmap.measurement import Measurement, Pose2D, SensorMount
from radarmap.proto_gen.radarmap.v1 import messages_pb2 as pb
from radarmap.proto_gen.radarmap.v1 import sensor_service_pb2 as spb
from radarmap.proto_gen.radarmap.v1 import sensor_service_pb2_grpc as sgrpc

DEFAULT_ADDRESS = "127.0.0.1:50051"
MAX_MESSAGE_BYTES = 64 * 1024 * 1024

_KINDS = {"profile": spb.FRAME_KIND_PROFILE, "raw": spb.FRAME_KIND_RAW, "both": spb.FRAME_KIND_BOTH}
_PATTERNS = {"saw": pb.PATTERN_SAW, "triangle": pb.PATTERN_TRIANGLE}
_WINDOWS = {"none": pb.WINDOW_NONE, "hann": pb.WINDOW_HANN}
_PATTERN_NAMES = {v: k for k, v in _PATTERNS.items()}
_WINDOW_NAMES = {v: k for k, v in _WINDOWS.items()}
CONFIG_FIELDS = ("pattern", "fstart", "slope", "nincr", "bw_mhz", "divisor", "samples", "padding", "window")


class ServerError(RadarmapError):
    """The server could not be reached or failed a request (not the caller's fault)."""

    def __init__(self, message: str, code: grpc.StatusCode | None = None) -> None:
        super().__init__(message)
        self.code = code


@dataclass(frozen=True)
class Frame:
    """One measurement from the server. `profile`/`range_m` are None for raw-only
    frames and `raw` is None for profile-only frames."""

    seq: int
    t_s: float
    revision: int
    pan_rad: float
    beamwidth_rad: float
    mount: SensorMount
    acquired_unix_ns: int
    received_unix_ns: int
    range_m: np.ndarray | None
    profile: np.ndarray | None
    raw: np.ndarray | None
    sample_rate_hz: float
    pose: Pose2D | None
    odometry: Pose2D | None
    client_dropped_total: int
    client_id: int

    @property
    def latency_s(self) -> float:
        """Host-clock delay from the start of acquisition to receipt."""
        return (self.received_unix_ns - self.acquired_unix_ns) * 1e-9

    def to_measurement(self, robot: Pose2D | None = None) -> Measurement:
        """As a mapper record; the robot pose is the simulator truth when the
        server has it, else `robot`, else the origin."""
        if self.profile is None:
            raise InputError("frame: a raw-only frame has no profile (stream kind 'profile' or 'both')")
        return Measurement(
            seq=self.seq,
            t_s=self.t_s,
            robot=robot or self.pose or Pose2D(0.0, 0.0, 0.0),
            mount=self.mount,
            pan_rad=self.pan_rad,
            beamwidth_rad=self.beamwidth_rad,
            range_m=self.range_m,
            profile=self.profile,
            raw_if=self.raw,
            config_revision=self.revision,
        )


def _pose(p: pb.RobotPose, present: bool) -> Pose2D | None:
    return Pose2D(p.x_m, p.y_m, p.theta_rad) if present else None


def frame_from_proto(m: spb.StreamFrame, received_unix_ns: int | None = None) -> Frame:
    h = m.header
    range_m = profile = raw = None
    rate = 0.0
    if m.HasField("profile"):
        profile = np.frombuffer(m.profile.amplitude_le_f32, dtype="<f4").astype(np.float32)  # writable copy
        range_m = m.profile.range_start_m + np.arange(profile.size, dtype=np.float64) * m.profile.range_bin_m
    if m.HasField("raw"):
        raw = np.frombuffer(m.raw.samples_le_i16, dtype="<i2").astype(np.int16)
        rate = m.raw.sample_rate_hz
    mt = h.mount
    return Frame(
        seq=h.seq,
        t_s=h.t_s,
        revision=h.config_revision,
        pan_rad=h.pan_rad,
        beamwidth_rad=h.beamwidth_rad,
        mount=SensorMount(mt.x_m, mt.y_m, mt.z_m, mt.yaw_rad, mt.tilt_rad),
        acquired_unix_ns=h.acquired_unix_ns,
        received_unix_ns=received_unix_ns if received_unix_ns is not None else time.time_ns(),
        range_m=range_m,
        profile=profile,
        raw=raw,
        sample_rate_hz=rate,
        pose=_pose(m.pose, m.HasField("pose")),
        odometry=_pose(m.odometry, m.HasField("odometry")),
        client_dropped_total=m.client_dropped_total,
        client_id=m.client_id,
    )


def message_to_dict(msg) -> dict[str, Any]:
    """Every field (defaults included), integers kept as ints, enums as names."""
    out: dict[str, Any] = {}
    for f in msg.DESCRIPTOR.fields:
        v = getattr(msg, f.name)
        is_repeated = getattr(f, "is_repeated", None)
        repeated = is_repeated if is_repeated is not None else f.label == f.LABEL_REPEATED
        if f.message_type is not None:
            if repeated:
                out[f.name] = [message_to_dict(x) for x in v]
            else:
                out[f.name] = message_to_dict(v) if msg.HasField(f.name) else None
        elif f.enum_type is not None:
            name = f.enum_type.values_by_number.get(v)
            out[f.name] = name.name if name is not None else v
        else:
            out[f.name] = list(v) if repeated else v
    return out


def config_to_dict(m: pb.SensorConfig) -> dict[str, Any]:
    """The configuration as plain values: pattern/window as 'saw'/'hann' names."""
    d = message_to_dict(m)
    d["pattern"] = _PATTERN_NAMES.get(m.pattern, "saw")
    d["window"] = _WINDOW_NAMES.get(m.window, "none")
    return d


def _set_request(fields: dict[str, Any]) -> spb.SetConfigRequest:
    req = spb.SetConfigRequest()
    for key, value in fields.items():
        if key == "expected_revision":
            if value is not None:
                req.expected_revision = int(value)
            continue
        if key not in CONFIG_FIELDS:
            raise InputError(f"{key}: unknown configuration field (expected one of {', '.join(CONFIG_FIELDS)})")
        if key == "pattern":
            if value not in _PATTERNS:
                raise InputError(f"pattern: {value!r} is invalid (expected 'saw' or 'triangle')")
            req.pattern = _PATTERNS[value]
        elif key == "window":
            if value not in _WINDOWS:
                raise InputError(f"window: {value!r} is invalid (expected 'none' or 'hann')")
            req.window = _WINDOWS[value]
        elif key == "bw_mhz":
            try:
                req.bw_mhz = float(value)
            except (TypeError, ValueError):
                raise InputError(f"bw_mhz: {value!r} is invalid (expected a number of MHz)") from None
        else:
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= int(value) < 2**32:
                raise InputError(f"{key}: {value!r} is invalid (expected a non-negative integer below 2^32)")
            setattr(req, key, int(value))
    return req


class RadarClient:
    """A connection to one sensor server.

    `timeout_s` bounds connecting and every unary call. Read-only calls are
    retried with exponential backoff while the server is unavailable (up to
    `retry_s` in total); `stream(reconnect=True)` resumes after a server restart.
    `channel_options` are extra grpc channel arguments.
    """

    def __init__(
        self,
        address: str = DEFAULT_ADDRESS,
        *,
        token: str | None = None,
        timeout_s: float = 5.0,
        tls_ca: str | bytes | None = None,
        retry_s: float = 10.0,
        channel_options: list[tuple[str, Any]] | None = None,
    ) -> None:
        self.address = address
        self.timeout_s = float(timeout_s)
        self.retry_s = float(retry_s)
        self._metadata = (("authorization", f"Bearer {token}"),) if token else ()
        self._tls_ca = tls_ca
        self._channel_options = list(channel_options or [])
        self._channel: grpc.Channel | None = None
        self._stub: sgrpc.RadarSensorStub | None = None
        self._connect()

    # -- connection ----------------------------------------------------------
    def _connect(self) -> None:
        opts = [
            ("grpc.max_receive_message_length", MAX_MESSAGE_BYTES),
            ("grpc.max_send_message_length", MAX_MESSAGE_BYTES),
            ("grpc.enable_retries", 0),
            *self._channel_options,
        ]
        if self._tls_ca is not None:
            ca = self._tls_ca if isinstance(self._tls_ca, bytes) else open(self._tls_ca, "rb").read()
            channel = grpc.secure_channel(self.address, grpc.ssl_channel_credentials(root_certificates=ca), opts)
        else:
            channel = grpc.insecure_channel(self.address, opts)
        try:
            grpc.channel_ready_future(channel).result(timeout=self.timeout_s)
        except grpc.FutureTimeoutError:
            channel.close()
            raise ServerError(
                f"server: {self.address} did not answer within {self.timeout_s:g} s", grpc.StatusCode.UNAVAILABLE
            ) from None
        self._channel = channel
        self._stub = sgrpc.RadarSensorStub(channel)

    def _reconnect(self) -> None:
        self.close()
        self._connect()

    def close(self) -> None:
        if self._channel is not None:
            self._channel.close()
            self._channel = None
            self._stub = None

    def __enter__(self) -> "RadarClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def stub(self) -> sgrpc.RadarSensorStub:
        if self._stub is None:
            self._connect()
        return self._stub

    # -- calls ---------------------------------------------------------------
    @staticmethod
    def _error(exc: grpc.RpcError) -> RadarmapError:
        code = exc.code() if hasattr(exc, "code") else None
        details = (exc.details() if hasattr(exc, "details") else None) or str(exc)
        if code in (grpc.StatusCode.INVALID_ARGUMENT, grpc.StatusCode.FAILED_PRECONDITION):
            return InputError(details)
        return ServerError(f"server: {details} ({code.name if code else 'error'})", code)

    def _call(self, name: str, request, *, retry: bool, timeout_s: float | None = None):
        deadline = time.monotonic() + self.retry_s
        delay = 0.05
        while True:
            try:
                return getattr(self.stub, name)(
                    request, timeout=timeout_s or self.timeout_s, metadata=self._metadata
                )
            except grpc.RpcError as exc:
                if retry and exc.code() == grpc.StatusCode.UNAVAILABLE and time.monotonic() + delay < deadline:
                    time.sleep(delay)
                    delay = min(delay * 2, 1.0)
                    continue
                raise self._error(exc) from None

    def get_config(self) -> dict[str, Any]:
        """The configuration in force: fields, derived values and `revision`."""
        return config_to_dict(self._call("GetConfig", spb.GetConfigRequest(), retry=True))

    def set_config(self, *, expected_revision: int | None = None, **fields) -> dict[str, Any]:
        """Changes the given fields (others keep their value); returns the new
        configuration. Invalid values raise InputError with the server's message
        naming the field and the allowed range; the server state is then unchanged."""
        req = _set_request({**fields, "expected_revision": expected_revision})
        return config_to_dict(self._call("SetConfig", req, retry=False))

    def measure(self, n: int = 1, raw: bool = True, profile: bool = True, timeout_s: float = 0.0) -> list[Frame]:
        """`n` consecutive measurements taken with the current configuration."""
        kind = _kind_of(raw, profile)
        req = spb.MeasureRequest(count=int(n), kind=kind, timeout_s=float(timeout_s))
        wait = (timeout_s or (5.0 + 0.05 * n)) + self.timeout_s
        resp = self._call("Measure", req, retry=True, timeout_s=wait)
        now = time.time_ns()
        return [frame_from_proto(f, now) for f in resp.frames]

    def stream(
        self,
        kind: str = "profile",
        *,
        queue_capacity: int = 0,
        duration_s: float | None = None,
        reconnect: bool = True,
        max_reconnect_s: float = 30.0,
    ) -> Iterator[Frame]:
        """Continuous measurement as an iterator of frames (close it, or break
        out of the loop, to stop; `duration_s` ends it after that many seconds).
        With `reconnect`, a lost server is retried with exponential backoff for
        up to `max_reconnect_s`; frames missed meanwhile show as a `seq` gap."""
        if kind not in _KINDS:
            raise InputError(f"kind: {kind!r} is invalid (expected 'profile', 'raw' or 'both')")
        if duration_s is not None and not duration_s > 0:
            raise InputError(f"duration_s: {duration_s} is invalid (expected a positive number of seconds)")
        req = spb.StreamRequest(kind=_KINDS[kind], queue_capacity=int(queue_capacity))
        end = None if duration_s is None else time.monotonic() + duration_s
        delay = 0.05
        while True:
            remaining = None if end is None else end - time.monotonic()
            if remaining is not None and remaining <= 0:
                return
            call = self.stub.Stream(req, timeout=remaining, metadata=self._metadata)
            try:
                for m in call:
                    delay = 0.05
                    yield frame_from_proto(m)
                return
            except grpc.RpcError as exc:
                if exc.code() == grpc.StatusCode.DEADLINE_EXCEEDED and end is not None:
                    return
                if exc.code() == grpc.StatusCode.CANCELLED:
                    return
                if not reconnect or exc.code() != grpc.StatusCode.UNAVAILABLE:
                    raise self._error(exc) from None
                t_end = time.monotonic() + max_reconnect_s
                while True:
                    time.sleep(delay)
                    delay = min(delay * 2, 2.0)
                    try:
                        self._reconnect()
                        break
                    except ServerError:
                        if time.monotonic() > t_end:
                            raise
            finally:
                call.cancel()

    def status(self) -> dict[str, Any]:
        """Pipeline counters, health, configuration revision and per-client accounting."""
        return message_to_dict(self._call("GetStatus", spb.GetStatusRequest(), retry=True))

    def set_sweep(self, amplitude_rad: float | None = None, period_s: float | None = None) -> dict[str, Any]:
        req = spb.SetSweepRequest()
        if amplitude_rad is not None:
            req.amplitude_rad = float(amplitude_rad)
        if period_s is not None:
            req.period_s = float(period_s)
        return message_to_dict(self._call("SetSweep", req, retry=False))

    def get_sweep(self) -> dict[str, Any]:
        return message_to_dict(self._call("GetSweep", spb.GetSweepRequest(), retry=True))

    def set_acquisition(self, running: bool) -> dict[str, Any]:
        """Holds (False) or resumes (True) acquisition; returns the status."""
        return message_to_dict(self._call("SetAcquisition", spb.SetAcquisitionRequest(running=running), retry=False))


def _kind_of(raw: bool, profile: bool) -> int:
    if raw and profile:
        return spb.FRAME_KIND_BOTH
    if raw:
        return spb.FRAME_KIND_RAW
    if profile:
        return spb.FRAME_KIND_PROFILE
    raise InputError("measure: raw=False, profile=False is invalid (expected at least one of raw, profile)")


__all__ = ["RadarClient", "Frame", "ServerError", "frame_from_proto", "message_to_dict", "DEFAULT_ADDRESS"]
