//! The probe operator (one sparse matrix for every window at every depth) gives the line-probe
//! profiles of the direct path, to rounding.

use faer::MatRef;
mod common;

use granresp::response::overload::respond_point;
use granresp::response::surface::overload_points;
use granresp::stress::forces::force_columns;
use granresp::stress::operator::ProbeOperator;
use granresp::stress::profiles::measure;

#[test]
fn probe_operator_equals_direct_line_probes_on_paper_100() {
    let (r, scene, setup) = common::paper_reference("paper-100", 2, 5.0, &[0.25, 0.5, 0.75, 1.0]);
    let tag = overload_points(r.world.grains(), scene.width(), 6.0)[0];
    let (_, loaded) = respond_point(&r, &setup, tag).unwrap();
    let x0 = r.world.grains().x[r.world.grains().row_of[tag as usize] as usize];
    let contacts = loaded.contacts();
    let l = setup.window_over_z;
    let direct = measure(&r.frame, loaded.grains(), &contacts, &[tag], x0, setup.f0, l);
    let op = ProbeOperator::build(&r.frame, loaded.grains(), &contacts, &[tag], x0, l);
    let f = force_columns(&contacts);
    let prof = op.apply(MatRef::from_column_major_slice(&f, f.len(), 1));
    let mut worst = 0.0f64;
    for (d, dp) in direct.iter().enumerate() {
        assert_eq!(op.grid, dp.grid);
        let [zz, xz, xx] = op.block(&prof, d, 0);
        let scale = dp.szz_loaded.iter().chain(&dp.sxx_loaded).fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in [(&zz, &dp.szz_loaded), (&xz, &dp.sxz_loaded), (&xx, &dp.sxx_loaded)] {
            for (u, v) in a.iter().zip(b.iter()) {
                worst = worst.max((u - v).abs() / scale);
            }
        }
    }
    eprintln!("largest difference: {worst:.2e} of the largest stress");
    assert!(worst < 1e-12, "{worst:e}");
}
