from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class Pattern(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    PATTERN_UNSPECIFIED: _ClassVar[Pattern]
    PATTERN_SAW: _ClassVar[Pattern]
    PATTERN_TRIANGLE: _ClassVar[Pattern]

class Window(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    WINDOW_UNSPECIFIED: _ClassVar[Window]
    WINDOW_NONE: _ClassVar[Window]
    WINDOW_HANN: _ClassVar[Window]
PATTERN_UNSPECIFIED: Pattern
PATTERN_SAW: Pattern
PATTERN_TRIANGLE: Pattern
WINDOW_UNSPECIFIED: Window
WINDOW_NONE: Window
WINDOW_HANN: Window

class SensorConfig(_message.Message):
    __slots__ = ("pattern", "fstart", "slope", "nincr", "bw_mhz", "divisor", "samples", "padding", "window", "sample_rate_hz", "range_bin_m", "min_range_m", "max_range_m", "measurement_duration_s", "max_measurement_rate_hz", "revision")
    PATTERN_FIELD_NUMBER: _ClassVar[int]
    FSTART_FIELD_NUMBER: _ClassVar[int]
    SLOPE_FIELD_NUMBER: _ClassVar[int]
    NINCR_FIELD_NUMBER: _ClassVar[int]
    BW_MHZ_FIELD_NUMBER: _ClassVar[int]
    DIVISOR_FIELD_NUMBER: _ClassVar[int]
    SAMPLES_FIELD_NUMBER: _ClassVar[int]
    PADDING_FIELD_NUMBER: _ClassVar[int]
    WINDOW_FIELD_NUMBER: _ClassVar[int]
    SAMPLE_RATE_HZ_FIELD_NUMBER: _ClassVar[int]
    RANGE_BIN_M_FIELD_NUMBER: _ClassVar[int]
    MIN_RANGE_M_FIELD_NUMBER: _ClassVar[int]
    MAX_RANGE_M_FIELD_NUMBER: _ClassVar[int]
    MEASUREMENT_DURATION_S_FIELD_NUMBER: _ClassVar[int]
    MAX_MEASUREMENT_RATE_HZ_FIELD_NUMBER: _ClassVar[int]
    REVISION_FIELD_NUMBER: _ClassVar[int]
    pattern: Pattern
    fstart: int
    slope: int
    nincr: int
    bw_mhz: float
    divisor: int
    samples: int
    padding: int
    window: Window
    sample_rate_hz: float
    range_bin_m: float
    min_range_m: float
    max_range_m: float
    measurement_duration_s: float
    max_measurement_rate_hz: float
    revision: int
    def __init__(self, pattern: _Optional[_Union[Pattern, str]] = ..., fstart: _Optional[int] = ..., slope: _Optional[int] = ..., nincr: _Optional[int] = ..., bw_mhz: _Optional[float] = ..., divisor: _Optional[int] = ..., samples: _Optional[int] = ..., padding: _Optional[int] = ..., window: _Optional[_Union[Window, str]] = ..., sample_rate_hz: _Optional[float] = ..., range_bin_m: _Optional[float] = ..., min_range_m: _Optional[float] = ..., max_range_m: _Optional[float] = ..., measurement_duration_s: _Optional[float] = ..., max_measurement_rate_hz: _Optional[float] = ..., revision: _Optional[int] = ...) -> None: ...

class SensorMount(_message.Message):
    __slots__ = ("x_m", "y_m", "z_m", "yaw_rad", "tilt_rad")
    X_M_FIELD_NUMBER: _ClassVar[int]
    Y_M_FIELD_NUMBER: _ClassVar[int]
    Z_M_FIELD_NUMBER: _ClassVar[int]
    YAW_RAD_FIELD_NUMBER: _ClassVar[int]
    TILT_RAD_FIELD_NUMBER: _ClassVar[int]
    x_m: float
    y_m: float
    z_m: float
    yaw_rad: float
    tilt_rad: float
    def __init__(self, x_m: _Optional[float] = ..., y_m: _Optional[float] = ..., z_m: _Optional[float] = ..., yaw_rad: _Optional[float] = ..., tilt_rad: _Optional[float] = ...) -> None: ...

class FrameHeader(_message.Message):
    __slots__ = ("seq", "t_s", "config_revision", "pan_rad", "beamwidth_rad", "mount", "acquired_unix_ns")
    SEQ_FIELD_NUMBER: _ClassVar[int]
    T_S_FIELD_NUMBER: _ClassVar[int]
    CONFIG_REVISION_FIELD_NUMBER: _ClassVar[int]
    PAN_RAD_FIELD_NUMBER: _ClassVar[int]
    BEAMWIDTH_RAD_FIELD_NUMBER: _ClassVar[int]
    MOUNT_FIELD_NUMBER: _ClassVar[int]
    ACQUIRED_UNIX_NS_FIELD_NUMBER: _ClassVar[int]
    seq: int
    t_s: float
    config_revision: int
    pan_rad: float
    beamwidth_rad: float
    mount: SensorMount
    acquired_unix_ns: int
    def __init__(self, seq: _Optional[int] = ..., t_s: _Optional[float] = ..., config_revision: _Optional[int] = ..., pan_rad: _Optional[float] = ..., beamwidth_rad: _Optional[float] = ..., mount: _Optional[_Union[SensorMount, _Mapping]] = ..., acquired_unix_ns: _Optional[int] = ...) -> None: ...

class RawFrame(_message.Message):
    __slots__ = ("header", "samples_le_i16", "n_samples", "sample_rate_hz")
    HEADER_FIELD_NUMBER: _ClassVar[int]
    SAMPLES_LE_I16_FIELD_NUMBER: _ClassVar[int]
    N_SAMPLES_FIELD_NUMBER: _ClassVar[int]
    SAMPLE_RATE_HZ_FIELD_NUMBER: _ClassVar[int]
    header: FrameHeader
    samples_le_i16: bytes
    n_samples: int
    sample_rate_hz: float
    def __init__(self, header: _Optional[_Union[FrameHeader, _Mapping]] = ..., samples_le_i16: _Optional[bytes] = ..., n_samples: _Optional[int] = ..., sample_rate_hz: _Optional[float] = ...) -> None: ...

class RangeProfile(_message.Message):
    __slots__ = ("header", "amplitude_le_f32", "n_bins", "range_start_m", "range_bin_m")
    HEADER_FIELD_NUMBER: _ClassVar[int]
    AMPLITUDE_LE_F32_FIELD_NUMBER: _ClassVar[int]
    N_BINS_FIELD_NUMBER: _ClassVar[int]
    RANGE_START_M_FIELD_NUMBER: _ClassVar[int]
    RANGE_BIN_M_FIELD_NUMBER: _ClassVar[int]
    header: FrameHeader
    amplitude_le_f32: bytes
    n_bins: int
    range_start_m: float
    range_bin_m: float
    def __init__(self, header: _Optional[_Union[FrameHeader, _Mapping]] = ..., amplitude_le_f32: _Optional[bytes] = ..., n_bins: _Optional[int] = ..., range_start_m: _Optional[float] = ..., range_bin_m: _Optional[float] = ...) -> None: ...

class RobotPose(_message.Message):
    __slots__ = ("t_s", "x_m", "y_m", "theta_rad", "ground_truth")
    T_S_FIELD_NUMBER: _ClassVar[int]
    X_M_FIELD_NUMBER: _ClassVar[int]
    Y_M_FIELD_NUMBER: _ClassVar[int]
    THETA_RAD_FIELD_NUMBER: _ClassVar[int]
    GROUND_TRUTH_FIELD_NUMBER: _ClassVar[int]
    t_s: float
    x_m: float
    y_m: float
    theta_rad: float
    ground_truth: bool
    def __init__(self, t_s: _Optional[float] = ..., x_m: _Optional[float] = ..., y_m: _Optional[float] = ..., theta_rad: _Optional[float] = ..., ground_truth: _Optional[bool] = ...) -> None: ...

class RunInfo(_message.Message):
    __slots__ = ("source", "scene_name", "seed", "scene_yaml", "config", "radarmap_version")
    SOURCE_FIELD_NUMBER: _ClassVar[int]
    SCENE_NAME_FIELD_NUMBER: _ClassVar[int]
    SEED_FIELD_NUMBER: _ClassVar[int]
    SCENE_YAML_FIELD_NUMBER: _ClassVar[int]
    CONFIG_FIELD_NUMBER: _ClassVar[int]
    RADARMAP_VERSION_FIELD_NUMBER: _ClassVar[int]
    source: str
    scene_name: str
    seed: int
    scene_yaml: str
    config: SensorConfig
    radarmap_version: str
    def __init__(self, source: _Optional[str] = ..., scene_name: _Optional[str] = ..., seed: _Optional[int] = ..., scene_yaml: _Optional[str] = ..., config: _Optional[_Union[SensorConfig, _Mapping]] = ..., radarmap_version: _Optional[str] = ...) -> None: ...

class LaserScanParams(_message.Message):
    __slots__ = ("angle_increment_rad", "max_range_m", "mount_yaw_rad", "n_beams", "t_s")
    ANGLE_INCREMENT_RAD_FIELD_NUMBER: _ClassVar[int]
    MAX_RANGE_M_FIELD_NUMBER: _ClassVar[int]
    MOUNT_YAW_RAD_FIELD_NUMBER: _ClassVar[int]
    N_BEAMS_FIELD_NUMBER: _ClassVar[int]
    T_S_FIELD_NUMBER: _ClassVar[int]
    angle_increment_rad: float
    max_range_m: float
    mount_yaw_rad: float
    n_beams: int
    t_s: float
    def __init__(self, angle_increment_rad: _Optional[float] = ..., max_range_m: _Optional[float] = ..., mount_yaw_rad: _Optional[float] = ..., n_beams: _Optional[int] = ..., t_s: _Optional[float] = ...) -> None: ...
