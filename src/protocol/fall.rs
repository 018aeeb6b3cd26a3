//! The capped fall of a rain (`preparation.max_fall_speed`): the grid falls as in SPEC
//! section 4, but no grain moves faster than `v_max`, as if it had reached a terminal
//! velocity in a surrounding medium. In SPEC's free fall the grains of row `k` hit the growing
//! heap at about `sqrt(2 g k (2 Rmax - dh))`, with `dh` the height one row adds to the heap
//! (`0.72 <D>` at the paper's parameters): the top rows of a tall grid land so fast that the
//! impacts overlap grains by more than the blow-up fraction at the paper's `kn`
//! (README, Deeper layers). With the cap every grain lands at most at `v_max`.

use crate::engine::{Friction, Tag, World};

/// Steps between two applications of the cap: a grain gains at most `g dt` of speed per step,
/// so between two applications it exceeds `v_max` by at most `CAP_EVERY g dt`
/// (`2.5e-2 sqrt(g <D>)` at the paper's parameters).
pub const CAP_EVERY: u64 = 10;

/// The capped stage lasts this many times the time a grain at the grid's top needs to reach
/// the bottom line at `v_max` (the time to reach `v_max` added).
pub const DURATION_MARGIN: f64 = 1.25;

/// What a capped fall did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FallRecord {
    /// Steps of the capped stage.
    pub steps: u64,
    /// Times a grain's velocity was scaled down to `v_max`, over all applications.
    pub capped: u64,
}

/// Runs the world's rain for `DURATION_MARGIN ((y_top - y_bottom) / v_max + v_max / g)`
/// (rounded up to `CAP_EVERY` steps), with `y_top` the highest mobile centre and `y_bottom`
/// the lowest fixed one, and every `CAP_EVERY` steps scales the velocity `(vx, vy)` of every
/// mobile grain faster than `v_max` (length/time) down to `v_max`, its direction and spin
/// kept. `g` is the gravity (length/time^2). After the stage the grains move freely again.
pub fn capped_fall<F: Friction>(w: &mut World<F>, v_max: f64, g: f64) -> FallRecord {
    let grains = w.grains();
    let top = (0..grains.len()).filter(|&k| !grains.is_fixed(k)).map(|k| grains.y[k]).fold(f64::MIN, f64::max);
    let bottom = (0..grains.len()).filter(|&k| grains.is_fixed(k)).map(|k| grains.y[k]).fold(f64::MAX, f64::min);
    let duration = DURATION_MARGIN * ((top - bottom).max(0.0) / v_max + v_max / g);
    let blocks = (duration / w.dt() / CAP_EVERY as f64).ceil() as u64;
    let mut too_fast: Vec<(Tag, f64, f64, f64)> = Vec::new();
    let mut capped = 0;
    for _ in 0..blocks {
        w.run(CAP_EVERY);
        let gr = w.grains();
        too_fast.clear();
        for k in 0..gr.len() {
            let speed = gr.vx[k].hypot(gr.vy[k]);
            if !gr.is_fixed(k) && speed > v_max {
                let s = v_max / speed;
                too_fast.push((gr.tag[k], s * gr.vx[k], s * gr.vy[k], gr.omega[k]));
            }
        }
        capped += too_fast.len() as u64;
        for &(tag, vx, vy, omega) in &too_fast {
            w.set_velocity(tag, vx, vy, omega);
        }
    }
    FallRecord { steps: blocks * CAP_EVERY, capped }
}
