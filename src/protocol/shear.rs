//! The shear stage of the sheared preparation: a layer at rest sheared quasi-statically by a
//! simple shear strain `gamma` between its fixed bottom line and a rough top plate made of
//! its own top grains, pressed down and dragged horizontally (README, Preparation histories).

use crate::engine::{Friction, Tag, World};
use crate::stress::fabric::{FabricPair, fabric};

/// Inertial number `I = gamma_dot <D> sqrt(rho / P)` of the shear: below `1e-3` a granular
/// shear is quasi-static (its stresses no longer depend on the rate).
pub const INERTIAL_NUMBER: f64 = 1e-3;

/// The plate's downward load per width `P`, in units of the layer's weight per width
/// `M g / W`: the vertical stress then goes from `P` under the plate to `2 P` at the bottom,
/// uniform within a factor 2 (without it the shear stress the top can carry, `mu` times the
/// weight of a row, would localise the whole shear under the top row).
pub const PLATE_LOAD_OVER_WEIGHT: f64 = 1.0;

/// The release lasts as long as a shear by this strain at the shear's rate: the load goes
/// down linearly to 0 while the plate grains are held horizontally (the shear held), at the
/// same quasi-static pace as the shear; an instant release throws the top up.
pub const RELEASE_STRAIN: f64 = 0.05;

/// The top plate: the `n_cols` highest mobile grains (one row's worth), by tag.
fn plate_grains<F: Friction>(w: &World<F>, n_cols: usize) -> Vec<Tag> {
    let g = w.grains();
    let mut mobile: Vec<usize> = (0..g.len()).filter(|&k| !g.is_fixed(k)).collect();
    mobile.sort_by(|&a, &b| g.y[b].total_cmp(&g.y[a]).then(g.tag[a].cmp(&g.tag[b])));
    let mut plate: Vec<Tag> = mobile.iter().take(n_cols).map(|&k| g.tag[k]).collect();
    plate.sort_unstable();
    plate
}

/// Mean height of the fixed grains' centres (the bottom line, `y = 0` for the rain), or 0
/// without fixed grains.
fn bottom_line<F: Friction>(w: &World<F>) -> f64 {
    let g = w.grains();
    let ys: Vec<f64> = (0..g.len()).filter(|&k| g.is_fixed(k)).map(|k| g.y[k]).collect();
    if ys.is_empty() { 0.0 } else { ys.iter().sum::<f64>() / ys.len() as f64 }
}

/// What a shear did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearRecord {
    /// Grains of the top plate.
    pub plate_grains: usize,
    /// Height `H` of the plate's mean centre above the bottom line at the start (length).
    pub height: f64,
    /// The plate's mean horizontal displacement `gamma H` at the end (length).
    pub displacement: f64,
    /// The drag speed `V = gamma_dot H` (length / time).
    pub speed: f64,
    /// The contact fabric at the end of the drag, the layer still sheared and loaded (`None`
    /// without contacts).
    pub under_shear: Option<FabricPair>,
    /// Steps of the shear and of the release.
    pub steps: u64,
}

/// Shears the layer at rest `w` (of `n_cols` grid columns, mean diameter `mean_d`, grain
/// density `rho` (mass per area)) by the simple shear strain `gamma`, the bottom line fixed.
///
/// The top plate ([`plate_grains`]) is pressed down by `P = PLATE_LOAD_OVER_WEIGHT M g / W`
/// shared equally among its grains, and after every step each plate grain's horizontal
/// velocity is set to `V` and its spin to 0 (a rough plate whose grains are dragged at one
/// horizontal velocity and move freely vertically, so that the layer may dilate); `V = gamma_dot H` with
/// `gamma_dot = INERTIAL_NUMBER sqrt(P / rho) / mean_d` and `H` the plate's height above the
/// bottom line. It stops when the plate's mean displacement (unwrapped) reaches `gamma H`,
/// records the fabric, then releases: the load goes down linearly to 0 over
/// `RELEASE_STRAIN / gamma_dot`, the plate grains held horizontally (velocity 0, no spin);
/// after that they are ordinary grains again (the top freed) and the shear is not reversed.
/// Positive `gamma` moves the top towards `+x`.
pub fn shear<F: Friction>(w: &mut World<F>, gamma: f64, n_cols: usize, mean_d: f64, rho: f64) -> ShearRecord {
    let plate = plate_grains(w, n_cols);
    let y0 = bottom_line(w);
    let row = |w: &World<F>, t: Tag| w.grains().row_of[t as usize] as usize;
    let height = plate.iter().map(|&t| w.grains().y[row(w, t)]).sum::<f64>() / plate.len() as f64 - y0;
    let pressure = PLATE_LOAD_OVER_WEIGHT * w.mobile_weight() / w.width();
    let load = pressure * w.width() / plate.len() as f64;
    for &t in &plate {
        w.set_vertical_load(t, load);
    }
    let speed = gamma.signum() * INERTIAL_NUMBER * (pressure / rho).sqrt() / mean_d * height;
    let target = gamma.abs() * height;
    let width = w.width();
    let first = w.step_count();
    let mut xs: Vec<f64> = plate.iter().map(|&t| w.grains().x[row(w, t)]).collect();
    let mut moved = 0.0f64;
    while moved.abs() < target {
        for &t in &plate {
            let vy = w.grains().vy[row(w, t)];
            w.set_velocity(t, speed, vy, 0.0);
        }
        w.step();
        let mut sum = 0.0;
        for (x, &t) in xs.iter_mut().zip(&plate) {
            let now = w.grains().x[row(w, t)];
            let dx = now - *x;
            sum += dx - width * (dx / width).round();
            *x = now;
        }
        moved += sum / plate.len() as f64;
    }
    let under_shear = fabric(&w.contacts());
    let dt_strain = speed.abs() / height * w.dt();
    let release = (RELEASE_STRAIN / dt_strain).ceil() as u64;
    for k in 0..release {
        let f = load * (1.0 - (k + 1) as f64 / release as f64);
        for &t in &plate {
            let vy = w.grains().vy[row(w, t)];
            w.set_velocity(t, 0.0, vy, 0.0);
            w.set_vertical_load(t, f);
        }
        w.step();
    }
    // The plate grains are free again, without external force (`+0.0`, as a rain's grains:
    // the release's last load `-(load * 0.0)` is `-0.0`).
    for &t in &plate {
        w.set_external_force(t, 0.0, 0.0);
    }
    ShearRecord {
        plate_grains: plate.len(),
        height,
        displacement: moved,
        speed,
        under_shear,
        steps: w.step_count() - first,
    }
}
