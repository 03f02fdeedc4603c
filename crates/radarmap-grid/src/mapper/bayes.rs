//! The log-odds baseline's cell loop (Probabilistic Robotics ch. 9).

use super::beam::{cell_step, sweep, Beam};
use crate::params::BayesParams;
use crate::sector::Sector;
use crate::tiles::{TileGrid, TILE_CELLS};

/// Log-odds occupancy filter with a binary inverse sensor model. The value
/// layer holds log-odds l for this algorithm (0 = unknown); `export` converts.
pub(super) fn sweep_bayes(grid: &mut TileGrid, sector: &Sector, beam: &Beam, p: &BayesParams) -> u64 {
    let it = beam.it;
    let (l_occ, l_free, l_min, l_max) = (p.l_occ, p.l_free, p.l_min, p.l_max);
    let res = cell_step(grid);
    sweep(grid, sector, beam.sx, |t, off, len, dx0, dy| {
        for k in 0..len {
            let i = (off + k) & (TILE_CELLS - 1);
            let dx = dx0 + k as f32 * res;
            let dist = (dx * dx + dy * dy).sqrt();
            let j = beam.axis.bin(dx, dy, dist);
            let (p_occ, p_free) = (it.p_occ[j], it.p_free[j]);
            if p_occ == p_free {
                continue;
            }
            let l_meas = if p_occ > p_free { l_occ } else { l_free };
            t.p[i] = (t.p[i] + l_meas).clamp(l_min, l_max);
            t.known[i] = 1;
        }
    })
}
