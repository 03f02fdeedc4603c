# Type stubs of the compiled extension radarmap._core (crates/radarmap-py). `./dev test` checks them against the
# built module with mypy's stubtest, so a binding that changes without its stub fails the suite.
# Units are in the names (SPEC §1); bad input raises radarmap.errors.InputError (SceneError for scene files).

from typing import Any, final

import numpy as np
import numpy.typing as npt

_F32 = npt.NDArray[np.float32]
_F64 = npt.NDArray[np.float64]
_I16 = npt.NDArray[np.int16]
__all__ = [
    "SensorConfig",
    "range_profiles",
    "range_profile",
    "detect",
    "cfar_alpha",
    "interpolate_peak_bin",
    "triangle_ramps",
    "triangle_profiles",
    "triangle_range_rate",
    "ramp_mean_profiles",
    "Scene",
    "Simulator",
    "scene_from_yaml",
    "GridMapper",
    "grid_throughput",
    "detect_targets_raw",
    "detect_targets_profiles",
    "CarvingMapper",
    "correlative_scores",
    "read_carving_evidence",
    "CARVING_KNOWN_MIN_EVIDENCE",
    "run_server",
]

_I64 = npt.NDArray[np.int64]

@final
class SensorConfig:
    """The Lambda's sweep configuration (DDS registers, ADC samples) and what follows from it."""

    def __new__(
        cls,
        *,
        pattern: str = "saw",
        fstart: int = 1920,
        slope: int = 128,
        nincr: int = 512,
        bw_mhz: float = 250.0,
        divisor: int = 8,
        samples: int = 288,
        padding: int = 1,
        window: str = "none",
    ) -> SensorConfig: ...
    @property
    def pattern(self) -> str: ...
    @property
    def window(self) -> str: ...
    @property
    def fstart(self) -> int: ...
    @property
    def slope(self) -> int: ...
    @property
    def nincr(self) -> int: ...
    @property
    def bw_mhz(self) -> float: ...
    @property
    def divisor(self) -> int: ...
    @property
    def samples(self) -> int: ...
    @property
    def padding(self) -> int: ...
    @property
    def sweep_duration_s(self) -> float: ...
    @property
    def start_frequency_hz(self) -> float: ...
    @property
    def center_frequency_hz(self) -> float: ...
    @property
    def wavelength_m(self) -> float: ...
    @property
    def step_register(self) -> int: ...
    @property
    def sample_rate_hz(self) -> float: ...
    @property
    def range_per_beat_hz_m(self) -> float: ...
    @property
    def fft_len(self) -> int: ...
    @property
    def n_bins(self) -> int: ...
    @property
    def range_bin_m(self) -> float: ...
    @property
    def min_range_m(self) -> float: ...
    @property
    def max_range_m(self) -> float: ...
    @property
    def max_unambiguous_range_m(self) -> float: ...
    @property
    def doppler_range_shift_m_per_mps(self) -> float: ...
    @property
    def measurement_duration_s(self) -> float: ...
    @property
    def max_measurement_rate_hz(self) -> float: ...
    @property
    def ramps_per_measurement(self) -> float: ...
    def range_axis_m(self) -> _F64: ...
    def to_dict(self) -> dict[str, Any]: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class Scene:
    """A parsed scene file (SPEC §4): walls, targets, robot trajectory, sensor mount and config."""

    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def rate_hz(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def config(self) -> SensorConfig: ...
    @property
    def has_laser(self) -> bool: ...
    @property
    def mount(self) -> tuple[float, float, float, float, float]:
        """(x_m, y_m, z_m, yaw_rad, tilt_rad) of the sensor in the robot frame."""
    def walls(self) -> list[dict[str, Any]]:
        """{material, thickness_m, points [(x_m, y_m)], closed} per wall."""
    def targets(self) -> list[dict[str, Any]]:
        """{kind, position (x_m, y_m) at t = 0, z_m, rcs_dbsm, velocity (vx, vy)} per target."""
    def robot_pose(self, t_s: float) -> tuple[float, float, float]:
        """Truth pose (x_m, y_m, theta_rad) at t_s."""
    def odometry_track(self, truth: _F64, seed: int) -> _F64:
        """The scene's odometry model dead-reckoning along (N, 3) true poses x_m, y_m, theta_rad: (N, 3)."""

@final
class Simulator:
    """The scene simulator: raw IF of the Lambda along the scene's trajectory."""

    def __new__(cls, scene: Scene, config: SensorConfig | None = None, seed: int | None = None) -> Simulator: ...
    @property
    def config(self) -> SensorConfig: ...
    @property
    def scene_name(self) -> str: ...
    @property
    def rate_hz(self) -> float: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def n_measurements(self) -> int: ...
    @property
    def next_t_s(self) -> float: ...
    @property
    def has_odometry_noise(self) -> bool: ...
    @property
    def laser_rate_hz(self) -> float | None: ...
    @property
    def mount(self) -> tuple[float, float, float, float, float]: ...
    def reset(self) -> None: ...
    def next_measurement(self) -> dict[str, Any]: ...
    def laser_scan(self, t_s: float) -> dict[str, Any] | None: ...
    def measure_at(
        self, x_m: float, y_m: float, z_m: float, yaw_rad: float, tilt_rad: float = 0.0, t_s: float = 0.0
    ) -> _I16: ...
    def returns_at(
        self, x_m: float, y_m: float, z_m: float, yaw_rad: float, tilt_rad: float = 0.0, t_s: float = 0.0
    ) -> list[dict[str, Any]]: ...
    def simulate_batch(self, n: int) -> dict[str, Any]: ...

@final
class GridMapper:
    """The thesis and Bayes occupancy-grid mappers (radarmap-grid)."""

    def __new__(
        cls, resolution_m: float = 0.05, algorithm: str = "thesis", params: dict[str, Any] | None = None
    ) -> GridMapper: ...
    @staticmethod
    def default_params(algorithm: str) -> dict[str, Any]: ...
    @staticmethod
    def param_names(algorithm: str) -> list[str]: ...
    @property
    def algorithm(self) -> str: ...
    @property
    def resolution_m(self) -> float: ...
    def params(self) -> dict[str, Any]: ...
    def integrate(
        self, sensor_xyz_m: Any, bearing_rad: float, beamwidth_rad: float, range_m: _F64, profile: _F32
    ) -> tuple[int, str | None]: ...
    def integrate_batch(
        self, sensor_xyz_m: _F64, bearing_rad: _F64, beamwidth_rad: _F64, range_m: _F64, profiles: _F32
    ) -> tuple[int, int, int]: ...
    def set_clip(self, clip: tuple[int, int, int, int] | None = None) -> None: ...
    def stats(self) -> dict[str, Any]: ...
    def export(self) -> dict[str, Any]: ...

@final
class CarvingMapper:
    """The arc-carving evidence grid (radarmap-grid carving)."""

    def __new__(cls, resolution_m: float = 0.05, params: dict[str, Any] | None = None) -> CarvingMapper: ...
    @staticmethod
    def default_params() -> dict[str, Any]: ...
    @staticmethod
    def param_names() -> list[str]: ...
    def params(self) -> dict[str, Any]: ...
    def integrate_batch(
        self,
        sensor_xy_m: _F64,
        bearing_rad: _F64,
        beamwidth_rad: _F64,
        min_range_m: _F64,
        max_range_m: _F64,
        offsets: _I64,
        range_m: _F64,
        sigma_m: _F64,
        weight: _F64,
        view_weight: _F64 | None = None,
    ) -> tuple[int, int, int]: ...
    def export(self) -> dict[str, Any]: ...
    def set_reflector_cells(self, cells: list[tuple[int, int, int]] | None = None) -> None: ...
    def fork(self) -> CarvingMapper: ...
    def refine(self) -> None: ...
    def stats(self) -> dict[str, Any]: ...

def scene_from_yaml(text: str, base_dir: str | None = None) -> Scene: ...
def range_profiles(config: SensorConfig, blocks: _I16) -> _F32: ...
def range_profile(config: SensorConfig, block: _I16) -> _F32: ...
def detect(
    profile: _F32,
    config: SensorConfig | None = None,
    *,
    method: str = "os-cfar",
    pfa: float = 1e-3,
    guard_cells: int = 2,
    training_cells: int = 8,
    rank_fraction: float = 0.75,
    threshold: float | None = None,
    range_bin_m: float | None = None,
    min_range_m: float | None = None,
    max_range_m: float | None = None,
    peaks_only: bool = True,
    interpolation: str = "gaussian",
) -> dict[str, Any]: ...
def cfar_alpha(method: str, n_training: int, pfa: float, rank_fraction: float = 0.75) -> float: ...
def interpolate_peak_bin(profile: _F32, bin: int, interpolation: str = "gaussian") -> tuple[float, float]: ...
def triangle_ramps(config: SensorConfig) -> tuple[list[Any], list[Any]]: ...
def triangle_profiles(
    config: SensorConfig, block: _I16, *, padding: int = 16, window: str = "hann", combine: str = "concatenate"
) -> dict[str, Any]: ...
def triangle_range_rate(
    config: SensorConfig,
    blocks: _I16,
    *,
    padding: int = 16,
    window: str = "hann",
    combine: str = "concatenate",
    min_range_m: float | None = None,
    max_range_m: float | None = None,
    interpolation: str = "gaussian",
) -> dict[str, Any]: ...
def ramp_mean_profiles(config: SensorConfig, blocks: _I16, *, padding: int = 4, window: str = "hann") -> _F32: ...
def detect_targets_raw(
    config: SensorConfig,
    blocks: _I16,
    *,
    pfa: float = 1e-4,
    padding: int = 4,
    guard_bins: int = 2,
    training_bins: int = 8,
    rank_fraction: float = 0.75,
) -> dict[str, Any]: ...
def detect_targets_profiles(
    profiles: _F32,
    *,
    range_bin_m: float,
    resolution_m: float,
    min_range_m: float,
    max_range_m: float,
    padding: int = 1,
    looks: float = 1.0,
    noise: str = "amplitude",
    db_per_unit: float = 1.0,
    pfa: float = 1e-4,
    guard_bins: int = 2,
    training_bins: int = 8,
    rank_fraction: float = 0.75,
) -> dict[str, Any]: ...
def correlative_scores(
    field: _F64,
    cell_m: float,
    points_m: _F64,
    weights: _F64,
    thetas_rad: _F64,
    offsets_x: _I64,
    offsets_y: _I64,
    group: int = 1,
) -> _F64:
    """Σ w·field(pose ⊕ point) for every (θ, x offset, y offset) of a window: (nθ, nx offsets, ny offsets)."""
CARVING_KNOWN_MIN_EVIDENCE: float
"""Evidence (views, free + reflector) that makes an arc-carving cell known."""

def read_carving_evidence(
    hit: _F32,
    free: _F32,
    *,
    prior: float,
    full_free_bins: float,
    p_free_floor: float,
    lam: float,
    lam_other: float,
    thin: bool,
    miss_halfwidth_rad: float,
) -> dict[str, Any]:
    """Evidence (rows, cols, bins) float32 → the map's layers (occupancy, known, normals, weights), each (rows, cols)."""
def grid_throughput(
    algorithm: str = "thesis",
    resolution_m: float = 0.05,
    target_m: float | None = ...,
    n: int = 2000,
    params: dict[str, Any] | None = None,
) -> dict[str, Any]: ...
def run_server(argv: list[str]) -> int:
    """Runs the sensor server with the radarmap-server command line argv until SIGINT/SIGTERM."""
