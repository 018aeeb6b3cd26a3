//! Regression: numerical guards of issue 12. A run to equilibrium whose grain has an infinite
//! kinetic energy with finite velocities (`1e200`: `inf > 2 inf` is false, so the energy
//! bound never tripped) or an infinite force is a blow-up naming the grain, its position and
//! the step; a grain whose surface crosses half the skin in a step, and a neighbour list
//! rebuilt on more than a quarter of the steps (a run that crawled to its step budget), are
//! blow-ups naming that cause; `deposit
//! --max-steps` below `equilibrium.check_interval` is refused; a grain table of 1e5 identical
//! grains is refused by its first overlapping pair before a world (and its 5e9-pair list) is
//! built; a checkpoint whose length field asks for 17 GB (CRC recomputed) is refused naming
//! the bytes and the memory limit.

mod common;

use common::{assert_refused as refused, checkpoint_length_fields, deposited, fix_checkpoint_crc, granresp, row};
use granresp::engine::{Frictional, World};
use granresp::protocol::{RunError, Tolerances, run_to_equilibrium};
use granresp::scene::Scene;
use std::process::Command;

/// The blow-up of a deposited paper-100 layer after `edit`, with the step it started at; its
/// `what` prefixed by the grain the error names.
fn blow_up_after(edit: impl FnOnce(&mut World<Frictional>, &Scene)) -> (u64, u64, String, String) {
    let (scene, mut w) = deposited("paper-100", 1);
    edit(&mut w, &scene);
    let start = w.step_count();
    let tol = Tolerances::deposition(&scene);
    match run_to_equilibrium(&mut w, &tol, 0.0, &mut |_| {}) {
        // The grain the error names, then what was seen there.
        Err(RunError::BlowUp { step, grain, x, y, what, cause }) => {
            (start, step, format!("grain {grain} (at x = {x:?}, y = {y:?}): {what}"), cause)
        }
        other => panic!("expected a blow-up, got {other:?}"),
    }
}

#[test]
fn an_infinite_kinetic_energy_of_finite_velocities_is_a_blow_up_naming_the_grain() {
    let (start, step, what, _) = blow_up_after(|w, _| w.set_velocity(50, 0.0, 1e200, 0.0));
    assert_eq!(step, start + 100, "detected at the first test (check_interval = 100)");
    assert!(what.starts_with("grain 50 (at x = "), "{what}");
    assert!(what.contains("infinite kinetic energy") && what.contains("vy = 1e200"), "{what}");
}

#[test]
fn an_infinite_force_is_a_blow_up_naming_the_grain_and_its_position() {
    let (start, step, what, _) = blow_up_after(|w, _| w.set_external_force(7, f64::INFINITY, 0.0));
    assert_eq!(step, start + 100);
    assert!(what.starts_with("grain 7 (at x = ") && what.contains("NaN or infinite"), "{what}");
}

/// Every mobile grain of a deposited layer thrown up by `skins` Verlet skins per step: no
/// contact, no overlap, the kinetic energy below the bound (it was there at the start).
fn thrown_up(skins: f64) -> (u64, u64, String, String) {
    blow_up_after(|w, scene| {
        let v = skins * scene.numerics.skin / w.dt();
        for tag in 0..w.grains().len() as u32 {
            if !w.grains().is_fixed(row(w, tag)) {
                w.set_velocity(tag, 0.0, v, 0.0);
            }
        }
    })
}

#[test]
fn grains_crossing_half_the_skin_in_a_step_are_a_blow_up_naming_the_grain_and_the_cause() {
    let (start, step, what, cause) = thrown_up(1.0);
    assert_eq!(step, start + 100);
    assert!(what.starts_with("grain ") && what.contains("moves its surface by"), "{what}");
    assert!(cause.contains("faster than the time step and the Verlet skin resolve"), "{cause}");
}

#[test]
fn a_list_rebuilt_every_other_step_is_a_blow_up_naming_the_cause() {
    // 0.3 skins per step: slower than the per-grain bound (half a skin), rebuilt every
    // second step. Without the cap the run went on to equilibrium.max_steps (2e7 steps).
    let (start, step, what, cause) = thrown_up(0.3);
    assert_eq!(step, start + 100);
    assert!(what.contains("the neighbour list was rebuilt") && what.contains("times in 100 steps"), "{what}");
    let rebuilds: u64 = what.split("rebuilt ").nth(1).and_then(|r| r.split(' ').next()).unwrap().parse().unwrap();
    assert!((45..=55).contains(&rebuilds), "{what}");
    assert!(cause.contains("faster than the time step"), "{cause}");
}

#[test]
fn max_steps_below_the_check_interval_is_refused_before_out_is_created() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("L");
    let o = granresp(&["deposit", "--preset", "paper-100", "--max-steps", "50", "--out", out.to_str().unwrap()]);
    refused(&o, &["--max-steps", "50", "equilibrium.check_interval = 100"]);
    assert!(!out.exists());
    // At the interval itself the run is one test long and stops with the budget it was given.
    let o = granresp(&[
        "deposit",
        "--preset",
        "paper-100",
        "--max-steps",
        "100",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("no equilibrium after 100 steps"), "{err}");
}

#[test]
fn a_table_of_identical_grains_is_refused_by_its_first_pair_before_a_world_is_built() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, "version = 1\n[layer]\nwidth = 10.0\n[gravity]\ng = 0.0\n").unwrap();
    let mut table = String::from("id,x,y,r,vx,vy,omega,fixed\n");
    for k in 0..100_000 {
        table.push_str(&format!("{k},2.0,2.0,0.5,0,0,0,0\n"));
    }
    let grains = dir.path().join("grains.csv");
    std::fs::write(&grains, table).unwrap();
    let out = dir.path().join("R");
    let o = granresp(&[
        "run",
        "--steps",
        "10",
        "--scene",
        scene.to_str().unwrap(),
        "--grains",
        grains.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    refused(&o, &["grains 0 and 1 overlap by 2.000", "numerics.max_overlap_fraction"]);
    assert!(!out.exists());
}

#[test]
fn a_checkpoint_asking_for_17_gb_is_refused_naming_the_bytes_and_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let layer = dir.path().join("L");
    let o = granresp(&["deposit", "--preset", "paper-100", "--seed", "1", "--quiet", "--out", layer.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut bytes = std::fs::read(layer.join("layer.ckpt")).unwrap();
    let at = checkpoint_length_fields(&bytes, 0)[2];
    let tags = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
    assert_eq!(tags, 128, "the field found is the tag count of 100 mobile + 28 fixed grains");
    bytes[at..at + 8].copy_from_slice(&4_250_000_000u64.to_le_bytes());
    fix_checkpoint_crc(&mut bytes, 0);
    let bad = dir.path().join("big.ckpt");
    std::fs::write(&bad, &bytes).unwrap();
    let out = dir.path().join("R");
    let o = Command::new(env!("CARGO_BIN_EXE_granresp"))
        .env("GRANRESP_MAX_MEMORY", "8000000000")
        .args(["respond", "--no-figures", "--layer", bad.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    refused(&o, &["big.ckpt", "grain tags", "17000000000 bytes", "memory limit of 8000000000 bytes"]);
    assert!(!out.exists());
}

#[test]
fn a_grain_spinning_far_beyond_the_time_step_is_a_blow_up_naming_it() {
    // Found by the fuzz harness: a checkpoint's angular velocity set to -4.4e14 kept the
    // grain sliding on its contacts without end (finite energies, no overlap).
    let (start, step, what, _) = blow_up_after(|w, _| w.set_velocity(12, 0.0, 0.0, -4.4e14));
    assert_eq!(step, start + 100);
    assert!(what.starts_with("grain 12 (at x = ") && what.contains("spin -4.400e14"), "{what}");
}
