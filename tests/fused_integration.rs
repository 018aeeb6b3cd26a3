//! On one thread, a step of a large world (16,384 rows or more) integrates the rows whose
//! forces are complete while the force kernel is still running (at its progress reports,
//! every 1024 slots); on two threads part 0 does not, and a world advanced one `step()` at a
//! time integrates in separate phases. All three must give the same state bit for bit, on a
//! layer with several reports per chunk, shaken so that contacts open, close and slide and
//! the list is rebuilt meanwhile.

mod common;

use granresp::bench::layers::tiled;
use granresp::engine::{Frictional, World};

/// The bits of `x, y, vx, vy, omega, fx, fy, torque` of every grain by tag, and of every
/// tangential history `(pair key, s, sliding)` by key.
type StateBits = (Vec<[u64; 8]>, Vec<(u64, u64, bool)>);

/// The state of `w` as [`StateBits`].
fn state_bits(w: &World<Frictional>) -> StateBits {
    let g = w.grains();
    let grains = g
        .row_of
        .iter()
        .map(|&r| {
            let r = r as usize;
            [g.x[r], g.y[r], g.vx[r], g.vy[r], g.omega[r], g.fx[r], g.fy[r], g.torque[r]].map(f64::to_bits)
        })
        .collect();
    let mut histories: Vec<(u64, u64, bool)> =
        w.histories().into_iter().map(|(k, s, sl)| (k, s.to_bits(), sl)).collect();
    histories.sort_unstable();
    (grains, histories)
}

/// The paper-100 layer tiled 140 times (16,940 rows), with random velocities of a tenth of
/// the grain-scale speed `sqrt(g D)`: contacts open, close and slide within a run.
fn shaken_layer() -> World<Frictional> {
    let (_, layer) = common::deposited("paper-100", 1);
    let mut w = tiled(&layer, 140).unwrap();
    assert!(w.grains().len() >= 16_384, "a layer large enough to integrate during the kernel");
    assert!(w.listed_pairs() >= 2 * 3 * 1024, "three reports per chunk: {} listed pairs", w.listed_pairs());
    let mut rng = common::Lcg(7);
    for tag in 0..w.grains().len() as u32 {
        let (vx, vy, omega) = (rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-0.5, 0.5));
        w.set_velocity(tag, vx, vy, omega);
    }
    w
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()
}

#[test]
fn integrating_during_the_force_kernel_changes_no_bit() {
    let w = shaken_layer();
    let steps = 600;
    let run = |threads| {
        let mut c = w.clone();
        pool(threads).install(|| c.run(steps));
        c
    };
    let (one, two) = (run(1), run(2));
    let mut stepwise = w.clone();
    pool(1).install(|| (0..steps).for_each(|_| stepwise.step()));

    let k = one.counters();
    assert!(k.rebuilds > w.counters().rebuilds, "the list is rebuilt during the run");
    assert!(one.last_counts().sliding > 0 || one.sliding_pairs().count() > 0, "some contacts slide");
    let reference = state_bits(&stepwise);
    assert!(state_bits(&one) == reference, "one thread (integrating during the kernel) against step by step");
    assert!(state_bits(&two) == reference, "two threads against step by step");
}

/// A load ramp inside one run ([`World::run_with_loads`]) against the same loads set between
/// single steps: grain 5 ramped down to 40 weights, grain 9000 to 10 and back to 0 (its
/// `+0` load restored), across rebuilds, on 1 and 2 threads.
#[test]
fn a_load_ramp_inside_one_run_changes_no_bit() {
    let w = shaken_layer();
    let steps = 400u64;
    let weight = -w.grains().fy[0];
    let loads = |s: u64| {
        [(5, 40.0 * weight * s as f64 / steps as f64), (9000, if s < steps / 2 { 10.0 * weight } else { 0.0 })]
    };
    let run = |threads| {
        let mut c = w.clone();
        pool(threads).install(|| {
            c.run_with_loads(steps, &mut |s, l| loads(s).into_iter().for_each(|(tag, f)| l.set_vertical_load(tag, f)))
        });
        c
    };
    let (one, two) = (run(1), run(2));
    let mut stepwise = w.clone();
    pool(1).install(|| {
        for s in 1..=steps {
            loads(s).into_iter().for_each(|(tag, f)| stepwise.set_vertical_load(tag, f));
            stepwise.step();
        }
    });
    assert!(one.counters().rebuilds > w.counters().rebuilds, "the list is rebuilt during the run");
    assert_eq!(stepwise.external_force(5).1, -40.0 * weight);
    let reference = state_bits(&stepwise);
    assert!(state_bits(&one) == reference, "one thread against step by step");
    assert!(state_bits(&two) == reference, "two threads against step by step");
}

/// Inside a run only one fused phase in 64 times its parts' force and integration work; the
/// others split their wall time in that proportion. The split must still count the fused
/// phases' integration: were the proportion never taken (all of a phase counted as force),
/// the integration time would be that of the run's first and last half-steps alone (0.24% of
/// the stepping time, measured with the proportion forced to 1); with it, the integration is
/// 30-40% of a step on this small layer.
#[test]
fn the_run_report_splits_the_fused_phases_into_force_and_integration() {
    let (_, mut w) = common::deposited("paper-100", 1);
    let before = *w.counters();
    w.run(640);
    let k = w.counters();
    let force = (k.t_force - before.t_force).as_secs_f64();
    let integration = (k.t_integrate - before.t_integrate).as_secs_f64();
    assert!(force > 0.0, "force time counted");
    let share = integration / (force + integration);
    assert!(share > 0.01, "integration share {share:.4} of the stepping time");
}
