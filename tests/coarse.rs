//! Coarse-grained stress fields against exact sums: at a height more than 4 kernel widths
//! from every grain centre, the x-integral of `sigma_yy` is the weight of the grains whose
//! centres lie above (static equilibrium of that set), and for the response, `F0`.

use faer::MatRef;
mod common;

use granresp::response::overload::respond_point;
use granresp::response::surface::overload_points;
use granresp::stress::coarse::{CUT, CoarseGrainOperator, FieldGrid};
use granresp::stress::forces::force_columns;

/// Heights at least `CUT w` from every centre (the kernel does not straddle any centre).
fn clear_heights(ys: &[f64], w: f64, lo: f64, hi: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut y = lo;
    while y < hi {
        if ys.iter().all(|&c| (c - y).abs() > CUT * w + 1e-3) {
            out.push(y);
        }
        y += 0.01;
    }
    out
}

#[test]
fn x_integral_of_sigma_yy_is_the_weight_above_and_the_response_is_f0() {
    let (r, scene, setup) = common::paper_reference("paper-100", 3, 5.0, &[1.0]);
    let g = r.world.grains();
    let width = scene.width();
    let kw = 0.01;
    let centres: Vec<f64> = (0..g.len()).map(|k| g.y[k]).collect();
    let ys = clear_heights(&centres, kw, 0.5, 4.0);
    assert!(ys.len() >= 3, "no clear height");
    let ys: Vec<f64> = ys.iter().step_by((ys.len() / 4).max(1)).cloned().collect();
    let nx = (width / (0.5 * kw)).ceil() as usize;
    let dx = width / nx as f64;
    let grid = FieldGrid { x0: 0.5 * dx, dx, nx, ys: ys.clone() };
    let integral = |gr: &granresp::engine::Grains, contacts: &[granresp::engine::Contact]| -> Vec<f64> {
        let op = CoarseGrainOperator::build(gr, contacts, width, grid.clone(), kw);
        let f = force_columns(contacts);
        let s = &op.matrix * MatRef::from_column_major_slice(&f, f.len(), 1);
        let npts = grid.len();
        (0..ys.len()).map(|iy| (0..nx).map(|ix| s[(npts + grid.index(ix, iy), 0)]).sum::<f64>() * dx).collect()
    };
    let unloaded = integral(g, &r.frame.contacts);
    for (iy, &y) in ys.iter().enumerate() {
        let above: f64 = (0..g.len()).filter(|&k| !g.is_fixed(k) && g.y[k] > y).map(|k| 1.0 / g.inv_mass[k]).sum();
        let rel = (unloaded[iy] - above).abs() / above;
        eprintln!("y = {y:.2}: integral {:.6} vs weight above {above:.6} ({rel:.1e})", unloaded[iy]);
        // The identity is exact for a layer in exact equilibrium (the kernel cut enters only
        // through contacts ending within 4 w of y, none here); the reference is static to
        // 1e-3 of F0 in its force balance (response criteria). Measured: at most 6.7e-5 in
        // absolute terms (1.7e-5 relative, near the top where the weight above is small).
        assert!((unloaded[iy] - above).abs() < 1e-3 * setup.f0, "y = {y}: {rel:e}");
    }
    let tag = overload_points(g, width, 6.0)[0];
    let (_, loaded) = respond_point(&r, &setup, tag).unwrap();
    let before: Vec<f64> = unloaded.clone();
    let after = integral(loaded.grains(), &loaded.contacts());
    let top = g.y[g.row_of[tag as usize] as usize];
    for (iy, &y) in ys.iter().enumerate() {
        if y > top {
            continue;
        }
        let moved: f64 = (0..g.len())
            .filter(|&k| !g.is_fixed(k))
            .map(|k| {
                let row = loaded.grains().row_of[g.tag[k] as usize] as usize;
                ((loaded.grains().y[row] > y) as u8 as f64 - (g.y[k] > y) as u8 as f64) / g.inv_mass[k]
            })
            .sum();
        let rel = ((after[iy] - before[iy]) - setup.f0 - moved).abs() / setup.f0;
        eprintln!("y = {y:.2}: response integral / F0 = {:.6}", (after[iy] - before[iy]) / setup.f0);
        // Measured: 4e-5, the response runs' equilibrium tolerance (1e-3 of F0 at most).
        assert!(rel < 1e-3, "y = {y}: {rel:e}");
    }
}
