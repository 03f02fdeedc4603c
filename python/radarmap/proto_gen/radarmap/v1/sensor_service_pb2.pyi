from radarmap.proto_gen.radarmap.v1 import messages_pb2 as _messages_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class FrameKind(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    FRAME_KIND_UNSPECIFIED: _ClassVar[FrameKind]
    FRAME_KIND_PROFILE: _ClassVar[FrameKind]
    FRAME_KIND_RAW: _ClassVar[FrameKind]
    FRAME_KIND_BOTH: _ClassVar[FrameKind]
FRAME_KIND_UNSPECIFIED: FrameKind
FRAME_KIND_PROFILE: FrameKind
FRAME_KIND_RAW: FrameKind
FRAME_KIND_BOTH: FrameKind

class GetConfigRequest(_message.Message):
    __slots__ = ()
    def __init__(self) -> None: ...

class SetConfigRequest(_message.Message):
    __slots__ = ("pattern", "fstart", "slope", "nincr", "bw_mhz", "divisor", "samples", "padding", "window", "expected_revision")
    PATTERN_FIELD_NUMBER: _ClassVar[int]
    FSTART_FIELD_NUMBER: _ClassVar[int]
    SLOPE_FIELD_NUMBER: _ClassVar[int]
    NINCR_FIELD_NUMBER: _ClassVar[int]
    BW_MHZ_FIELD_NUMBER: _ClassVar[int]
    DIVISOR_FIELD_NUMBER: _ClassVar[int]
    SAMPLES_FIELD_NUMBER: _ClassVar[int]
    PADDING_FIELD_NUMBER: _ClassVar[int]
    WINDOW_FIELD_NUMBER: _ClassVar[int]
    EXPECTED_REVISION_FIELD_NUMBER: _ClassVar[int]
    pattern: _messages_pb2.Pattern
    fstart: int
    slope: int
    nincr: int
    bw_mhz: float
    divisor: int
    samples: int
    padding: int
    window: _messages_pb2.Window
    expected_revision: int
    def __init__(self, pattern: _Optional[_Union[_messages_pb2.Pattern, str]] = ..., fstart: _Optional[int] = ..., slope: _Optional[int] = ..., nincr: _Optional[int] = ..., bw_mhz: _Optional[float] = ..., divisor: _Optional[int] = ..., samples: _Optional[int] = ..., padding: _Optional[int] = ..., window: _Optional[_Union[_messages_pb2.Window, str]] = ..., expected_revision: _Optional[int] = ...) -> None: ...

class MeasureRequest(_message.Message):
    __slots__ = ("count", "kind", "timeout_s")
    COUNT_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    TIMEOUT_S_FIELD_NUMBER: _ClassVar[int]
    count: int
    kind: FrameKind
    timeout_s: float
    def __init__(self, count: _Optional[int] = ..., kind: _Optional[_Union[FrameKind, str]] = ..., timeout_s: _Optional[float] = ...) -> None: ...

class MeasureResponse(_message.Message):
    __slots__ = ("frames",)
    FRAMES_FIELD_NUMBER: _ClassVar[int]
    frames: _containers.RepeatedCompositeFieldContainer[StreamFrame]
    def __init__(self, frames: _Optional[_Iterable[_Union[StreamFrame, _Mapping]]] = ...) -> None: ...

class StreamRequest(_message.Message):
    __slots__ = ("kind", "queue_capacity")
    KIND_FIELD_NUMBER: _ClassVar[int]
    QUEUE_CAPACITY_FIELD_NUMBER: _ClassVar[int]
    kind: FrameKind
    queue_capacity: int
    def __init__(self, kind: _Optional[_Union[FrameKind, str]] = ..., queue_capacity: _Optional[int] = ...) -> None: ...

class StreamFrame(_message.Message):
    __slots__ = ("header", "raw", "profile", "pose", "odometry", "client_dropped_total", "client_id")
    HEADER_FIELD_NUMBER: _ClassVar[int]
    RAW_FIELD_NUMBER: _ClassVar[int]
    PROFILE_FIELD_NUMBER: _ClassVar[int]
    POSE_FIELD_NUMBER: _ClassVar[int]
    ODOMETRY_FIELD_NUMBER: _ClassVar[int]
    CLIENT_DROPPED_TOTAL_FIELD_NUMBER: _ClassVar[int]
    CLIENT_ID_FIELD_NUMBER: _ClassVar[int]
    header: _messages_pb2.FrameHeader
    raw: _messages_pb2.RawFrame
    profile: _messages_pb2.RangeProfile
    pose: _messages_pb2.RobotPose
    odometry: _messages_pb2.RobotPose
    client_dropped_total: int
    client_id: int
    def __init__(self, header: _Optional[_Union[_messages_pb2.FrameHeader, _Mapping]] = ..., raw: _Optional[_Union[_messages_pb2.RawFrame, _Mapping]] = ..., profile: _Optional[_Union[_messages_pb2.RangeProfile, _Mapping]] = ..., pose: _Optional[_Union[_messages_pb2.RobotPose, _Mapping]] = ..., odometry: _Optional[_Union[_messages_pb2.RobotPose, _Mapping]] = ..., client_dropped_total: _Optional[int] = ..., client_id: _Optional[int] = ...) -> None: ...

class GetStatusRequest(_message.Message):
    __slots__ = ()
    def __init__(self) -> None: ...

class ClientStatus(_message.Message):
    __slots__ = ("id", "peer", "kind", "sent", "dropped", "queued", "queue_capacity", "connected_s", "rpc")
    ID_FIELD_NUMBER: _ClassVar[int]
    PEER_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    SENT_FIELD_NUMBER: _ClassVar[int]
    DROPPED_FIELD_NUMBER: _ClassVar[int]
    QUEUED_FIELD_NUMBER: _ClassVar[int]
    QUEUE_CAPACITY_FIELD_NUMBER: _ClassVar[int]
    CONNECTED_S_FIELD_NUMBER: _ClassVar[int]
    RPC_FIELD_NUMBER: _ClassVar[int]
    id: int
    peer: str
    kind: FrameKind
    sent: int
    dropped: int
    queued: int
    queue_capacity: int
    connected_s: float
    rpc: str
    def __init__(self, id: _Optional[int] = ..., peer: _Optional[str] = ..., kind: _Optional[_Union[FrameKind, str]] = ..., sent: _Optional[int] = ..., dropped: _Optional[int] = ..., queued: _Optional[int] = ..., queue_capacity: _Optional[int] = ..., connected_s: _Optional[float] = ..., rpc: _Optional[str] = ...) -> None: ...

class ServerStatus(_message.Message):
    __slots__ = ("acquired", "processed", "published", "healthy", "health", "config_revision", "clients", "frontend", "pan_source", "running", "as_fast_as_possible", "rate_hz", "clients_total", "dropped_total", "sent_total", "frontend_errors", "sensor_time_s", "version", "sweep", "last_seq")
    ACQUIRED_FIELD_NUMBER: _ClassVar[int]
    PROCESSED_FIELD_NUMBER: _ClassVar[int]
    PUBLISHED_FIELD_NUMBER: _ClassVar[int]
    HEALTHY_FIELD_NUMBER: _ClassVar[int]
    HEALTH_FIELD_NUMBER: _ClassVar[int]
    CONFIG_REVISION_FIELD_NUMBER: _ClassVar[int]
    CLIENTS_FIELD_NUMBER: _ClassVar[int]
    FRONTEND_FIELD_NUMBER: _ClassVar[int]
    PAN_SOURCE_FIELD_NUMBER: _ClassVar[int]
    RUNNING_FIELD_NUMBER: _ClassVar[int]
    AS_FAST_AS_POSSIBLE_FIELD_NUMBER: _ClassVar[int]
    RATE_HZ_FIELD_NUMBER: _ClassVar[int]
    CLIENTS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    DROPPED_TOTAL_FIELD_NUMBER: _ClassVar[int]
    SENT_TOTAL_FIELD_NUMBER: _ClassVar[int]
    FRONTEND_ERRORS_FIELD_NUMBER: _ClassVar[int]
    SENSOR_TIME_S_FIELD_NUMBER: _ClassVar[int]
    VERSION_FIELD_NUMBER: _ClassVar[int]
    SWEEP_FIELD_NUMBER: _ClassVar[int]
    LAST_SEQ_FIELD_NUMBER: _ClassVar[int]
    acquired: int
    processed: int
    published: int
    healthy: bool
    health: str
    config_revision: int
    clients: _containers.RepeatedCompositeFieldContainer[ClientStatus]
    frontend: str
    pan_source: str
    running: bool
    as_fast_as_possible: bool
    rate_hz: float
    clients_total: int
    dropped_total: int
    sent_total: int
    frontend_errors: int
    sensor_time_s: float
    version: str
    sweep: SweepState
    last_seq: int
    def __init__(self, acquired: _Optional[int] = ..., processed: _Optional[int] = ..., published: _Optional[int] = ..., healthy: _Optional[bool] = ..., health: _Optional[str] = ..., config_revision: _Optional[int] = ..., clients: _Optional[_Iterable[_Union[ClientStatus, _Mapping]]] = ..., frontend: _Optional[str] = ..., pan_source: _Optional[str] = ..., running: _Optional[bool] = ..., as_fast_as_possible: _Optional[bool] = ..., rate_hz: _Optional[float] = ..., clients_total: _Optional[int] = ..., dropped_total: _Optional[int] = ..., sent_total: _Optional[int] = ..., frontend_errors: _Optional[int] = ..., sensor_time_s: _Optional[float] = ..., version: _Optional[str] = ..., sweep: _Optional[_Union[SweepState, _Mapping]] = ..., last_seq: _Optional[int] = ...) -> None: ...

class SweepState(_message.Message):
    __slots__ = ("amplitude_rad", "period_s", "pan_rad", "source")
    AMPLITUDE_RAD_FIELD_NUMBER: _ClassVar[int]
    PERIOD_S_FIELD_NUMBER: _ClassVar[int]
    PAN_RAD_FIELD_NUMBER: _ClassVar[int]
    SOURCE_FIELD_NUMBER: _ClassVar[int]
    amplitude_rad: float
    period_s: float
    pan_rad: float
    source: str
    def __init__(self, amplitude_rad: _Optional[float] = ..., period_s: _Optional[float] = ..., pan_rad: _Optional[float] = ..., source: _Optional[str] = ...) -> None: ...

class SetSweepRequest(_message.Message):
    __slots__ = ("amplitude_rad", "period_s")
    AMPLITUDE_RAD_FIELD_NUMBER: _ClassVar[int]
    PERIOD_S_FIELD_NUMBER: _ClassVar[int]
    amplitude_rad: float
    period_s: float
    def __init__(self, amplitude_rad: _Optional[float] = ..., period_s: _Optional[float] = ...) -> None: ...

class GetSweepRequest(_message.Message):
    __slots__ = ()
    def __init__(self) -> None: ...

class SetAcquisitionRequest(_message.Message):
    __slots__ = ("running",)
    RUNNING_FIELD_NUMBER: _ClassVar[int]
    running: bool
    def __init__(self, running: _Optional[bool] = ...) -> None: ...
