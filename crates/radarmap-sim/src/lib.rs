//! radarmap-sim (to be written).
