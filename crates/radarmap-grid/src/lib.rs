//! radarmap-grid (to be written).
