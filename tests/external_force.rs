//! External forces on grains that meet nothing: velocity Verlet is exact for a constant force,
//! so a grain of mass `m` under gravity `g` and an external force `(fx, fy)` is, after a time
//! `t` from rest, at `x0 + fx t^2 / (2m)`, `y0 + (fy/m - g) t^2 / 2` (derived here, not taken
//! from the code). The loaded grains sit inside a lane group of the integrator (rows 9 and
//! 17 of 24 at the start, moved by the re-sorts), the forces change between runs of many
//! steps (the fused phases), and the grains fall through many neighbour builds and re-sorts.
mod common;

use common::{mobile, row, world};
use granresp::engine::{Frictional, World};
use granresp::scene::Scene;

const N: u32 = 24;
const SPACING: f64 = 3.0;
const Y0: f64 = 100.0;
const R: f64 = 0.5;

/// `N` grains at rest in one row, `SPACING` apart: no two ever touch.
fn spread_row() -> (Scene, World<Frictional>) {
    let mut scene = Scene::default();
    scene.layer.width = N as f64 * SPACING;
    let recs: Vec<_> = (0..N).map(|t| mobile(t, (t as f64 + 0.5) * SPACING, Y0, R, 0.0, 0.0, 0.0)).collect();
    let w = world::<Frictional>(&scene, &recs);
    (scene, w)
}

/// Position and velocity `(x, y, vx, vy)` of grain `tag`.
fn state(w: &World<Frictional>, tag: u32) -> [f64; 4] {
    let (g, k) = (w.grains(), row(w, tag));
    [g.x[k], g.y[k], g.vx[k], g.vy[k]]
}

/// Constant acceleration `(ax, ay)` for a time `t` from `(x, y, vx, vy)`.
fn ballistic([x, y, vx, vy]: [f64; 4], (ax, ay): (f64, f64), t: f64) -> [f64; 4] {
    [x + vx * t + 0.5 * ax * t * t, y + vy * t + 0.5 * ay * t * t, vx + ax * t, vy + ay * t]
}

fn assert_near(got: [f64; 4], want: [f64; 4], what: &str) {
    for (f, (g, w)) in ["x", "y", "vx", "vy"].iter().zip(got.iter().zip(want)) {
        assert!((g - w).abs() <= 1e-9 * (1.0 + w.abs()), "{what}: {f} = {g}, analytic {w}");
    }
}

#[test]
fn loaded_grains_inside_a_lane_group_follow_their_constant_forces_through_rebuilds_and_sorts() {
    let (scene, mut w) = spread_row();
    let (g, dt) = (scene.gravity.g, w.dt());
    let m = common::disk_mass(scene.grains.density, R);
    let start: Vec<[f64; 4]> = (0..N).map(|t| state(&w, t)).collect();
    // Grain 9 is pushed sideways and up, grain 17 down; the pushes start with the next run.
    let (fx, fy, f17) = (0.3 * m * g, 0.5 * m * g, 2.0 * m * g);
    w.set_external_force(9, fx, fy);
    w.set_vertical_load(17, f17);
    w.evaluate_forces();
    let steps = 4000u64;
    w.run(steps);
    let t1 = steps as f64 * dt;
    let accel = |t: u32| match t {
        9 => (fx / m, fy / m - g),
        17 => (0.0, -f17 / m - g),
        _ => (0.0, -g),
    };
    for t in 0..N {
        assert_near(state(&w, t), ballistic(start[t as usize], accel(t), t1), &format!("grain {t} after the pushes"));
    }
    let c = w.counters();
    assert!(c.rebuilds >= 20 && c.sorts >= 2, "the fall must cross builds and sorts: {c:?}");
    // Grain 9 released, grain 17 pushed sideways: the x push alone marks its row.
    let after_pushes: Vec<[f64; 4]> = (0..N).map(|t| state(&w, t)).collect();
    w.set_external_force(9, 0.0, 0.0);
    w.set_external_force(17, -fx, 0.0);
    w.evaluate_forces();
    w.run(steps);
    let released = |t: u32| if t == 17 { (-fx / m, -g) } else { (0.0, -g) };
    for t in 0..N {
        let want = ballistic(after_pushes[t as usize], released(t), t1);
        assert_near(state(&w, t), want, &format!("grain {t} after the release"));
    }
}
