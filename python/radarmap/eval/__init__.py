"""Ground truth and map-quality metrics (pure Python + numpy/scipy)."""

from radarmap.eval.grid import Grid, as_grid, resample_to  # noqa: F401
from radarmap.eval.metrics import (  # noqa: F401
    MapScores,
    consistency,
    evaluate_map,
    near_trajectory_mask,
    roc_auc,
)
from radarmap.eval.truth import (  # noqa: F401
    lidar_truth_map,
    rasterize_segments,
    truth_scene,
    wall_segments,
)
