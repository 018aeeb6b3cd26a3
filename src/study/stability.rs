//! The stability matrix (issue 12): how the deposition and one overload response of a
//! preset layer end when the contact stiffness, the size ratio, the friction, the damping
//! and the overload are pushed to their extremes.
//!
//! Design: a full product of the five axes (6 x 4 x 5 x 4 x 5 = 2400 cells, each a
//! deposition and a response) is out of reach, and most of it says nothing new. Instead every
//! axis is varied **alone around the paper point** (`kn = 1000`, `kt = 0.75 kn`,
//! `Rmax/Rmin = 2`, `mu = 0.5`, `zeta = 1`, `F0 = 5` weights), which gives each axis' own
//! limit, plus the **kn x F0 map**, the one pair whose interplay decides stability (the
//! overload's indentation `F0/kn` against the overlap limit), and one cell of a time step far
//! above the stability limit. The time step follows the scene's rule (`t_c / 50` of the
//! stiffest mode) unless a cell sets `numerics.dt`, so `kn = 1e7` costs 100 times the steps of
//! `kn = 1e3`.
//!
//! A cell's deposition and response each end **static** (the five criteria hold), **refused**
//! (the scene's validation names the key), **blew up** (the named cause) or **not static**
//! (the step budget ran out). The energy rise of a deposition is the largest increase of the
//! total mechanical energy `KE + elastic + m g y` over its value at the start, at any test,
//! relative to the energy the run dissipated: damping and friction only remove energy, so a
//! rise is energy made by the integrator (0 for a stable run).

use crate::engine::{Friction, World};
use crate::io::figures::grid::{GridCell, GridRow, outcome_grid};
use crate::protocol::{Advance, Layer, RunError, RunState, Tolerances};
use crate::response::overload::{ResponseSetup, prepare_reference, respond_point};
use crate::response::surface::overload_points;
use crate::scene::Scene;
use crate::stress::profiles::PAPER_WINDOW_OVER_Z;
use crate::study::{StudyObserver, claim_out_dir, write_json, write_text};
use crate::with_world;
use anyhow::Result;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// One cell of the matrix: the values of the five varied parameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Cell {
    /// Which design block the cell belongs to (`kn`, `r_ratio`, `mu`, `zeta`, `f0`,
    /// `kn x f0`, `dt`).
    pub block: String,
    /// Normal stiffness `kn` (force per length); `kt` is scaled with it.
    pub kn: f64,
    /// Size ratio `Rmax / Rmin` (at the preset's mean diameter `Rmin + Rmax`).
    pub r_ratio: f64,
    /// Coulomb friction coefficient.
    pub mu: f64,
    /// Normal damping ratio.
    pub zeta: f64,
    /// Overload in mean grain weights.
    pub f0_weights: f64,
    /// `numerics.dt` set by the cell (0: the scene's rule).
    pub dt: f64,
}

/// How a stage (deposition or response) of a cell ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stage {
    /// `static`, `refused`, `blew up`, `not static`, or `skipped` (the deposition failed).
    pub status: String,
    /// The refusal's or the blow-up's message (empty when static).
    pub cause: String,
    /// Steps of the stage.
    pub steps: u64,
    /// Wall time of the stage (s).
    pub wall_s: f64,
}

impl Stage {
    fn skipped() -> Stage {
        Stage { status: "skipped".into(), cause: String::new(), steps: 0, wall_s: 0.0 }
    }

    fn of_error(e: &RunError, steps: u64, wall_s: f64) -> Stage {
        let status = match e {
            RunError::BlowUp { .. } => "blew up",
            RunError::NotStatic { .. } => "not static",
            RunError::Stopped { .. } => "stopped",
        };
        Stage { status: status.into(), cause: e.to_string(), steps, wall_s }
    }
}

/// What one cell gave.
#[derive(Clone, Debug, Serialize)]
pub struct CellResult {
    /// The cell.
    pub cell: Cell,
    /// The deposition.
    pub deposit: Stage,
    /// Largest rise of the deposition's mechanical energy over its start, relative to the
    /// energy it dissipated (0 when it never rose).
    pub energy_rise: f64,
    /// The response of one overload point (the first surface grain of the spacing rule).
    pub response: Stage,
}

/// The grid of cells: each axis alone around the paper point, the kn x F0 map, and a time
/// step far above the limit; `quick`: the smallest grid that still has every outcome (the
/// paper point, the softest and stiffest kn, the largest F0, the large time step).
pub fn design(quick: bool) -> Vec<Cell> {
    let paper = Cell { block: String::new(), kn: 1e3, r_ratio: 2.0, mu: 0.5, zeta: 1.0, f0_weights: 5.0, dt: 0.0 };
    let with = |block: &str, f: &dyn Fn(&mut Cell)| {
        let mut c = Cell { block: block.into(), ..paper.clone() };
        f(&mut c);
        c
    };
    if quick {
        return vec![
            with("paper", &|_| {}),
            with("kn", &|c| c.kn = 1e2),
            with("f0", &|c| c.f0_weights = 1000.0),
            with("dt", &|c| c.dt = 1.0),
        ];
    }
    let mut cells = Vec::new();
    for kn in [1e2, 1e3, 1e4, 1e5, 1e6, 1e7] {
        cells.push(with("kn", &|c| c.kn = kn));
    }
    for r in [1.0, 2.0, 5.0, 10.0] {
        cells.push(with("r_ratio", &|c| c.r_ratio = r));
    }
    for mu in [0.0, 0.1, 0.5, 1.0, 10.0] {
        cells.push(with("mu", &|c| c.mu = mu));
    }
    for zeta in [0.0, 0.1, 1.0, 5.0] {
        cells.push(with("zeta", &|c| c.zeta = zeta));
    }
    for f0 in [1.0, 5.0, 100.0, 1000.0] {
        cells.push(with("f0", &|c| c.f0_weights = f0));
    }
    for kn in [1e2, 1e4, 1e5, 1e7] {
        for f0 in [1.0, 100.0, 1000.0] {
            cells.push(with("kn x f0", &|c| (c.kn, c.f0_weights) = (kn, f0)));
        }
    }
    cells.push(with("dt", &|c| c.dt = 1.0));
    cells
}

/// The scene of `cell` on `preset`: `kt` scaled with `kn` by the preset's ratio, the radii
/// `Rmin, Rmax` at the preset's mean diameter with `Rmax / Rmin = r_ratio`.
pub fn cell_scene(preset: &Scene, cell: &Cell) -> Scene {
    let mut s = preset.clone();
    s.contact.kt = preset.contact.kt / preset.contact.kn * cell.kn;
    s.contact.kn = cell.kn;
    let d = preset.grains.r_min + preset.grains.r_max;
    s.grains.r_min = d / (1.0 + cell.r_ratio);
    s.grains.r_max = d * cell.r_ratio / (1.0 + cell.r_ratio);
    s.contact.mu = cell.mu;
    s.contact.zeta = cell.zeta;
    s.overload.f0 = cell.f0_weights;
    s.numerics.dt = cell.dt;
    s
}

/// Total mechanical energy: kinetic, elastic, gravitational.
fn mechanical_energy<F: Friction>(w: &World<F>) -> f64 {
    w.kinetic_energy() + w.elastic_energy() + w.potential_energy()
}

/// Deposits `layer` to the deposition criteria, pausing at every test to follow the energy:
/// the outcome (or the error) with the steps and the relative energy rise.
fn deposit_watched<F: Friction>(w: &mut World<F>, scene: &Scene) -> (Result<u64, RunError>, u64, f64) {
    let tol = Tolerances::deposition(scene);
    let mut run = RunState::start(w, &tol, 0.0);
    let first = w.step_count();
    let e0 = mechanical_energy(w);
    let mut rise: f64 = 0.0;
    loop {
        match run.advance(w, &tol, 0.0, &mut |_| {}, &mut |_| true, |w, n| w.run(n)) {
            Ok(Advance::Paused) => rise = rise.max(mechanical_energy(w) - e0),
            Ok(Advance::Done(o)) => {
                let lost = (e0 - mechanical_energy(w)).abs().max(f64::MIN_POSITIVE);
                return (Ok(o.steps), o.steps, rise.max(mechanical_energy(w) - e0) / lost);
            }
            Err(e) => {
                let lost = (e0 - mechanical_energy(w)).abs().max(f64::MIN_POSITIVE);
                return (Err(e), w.step_count() - first, rise / lost);
            }
        }
    }
}

/// The response of the first overload point of the deposited world `w` (spacing 6 `<D>`,
/// probes at the bottom and half depth).
fn respond_first<F: Friction>(w: World<F>, scene: &Scene) -> Stage {
    let t0 = Instant::now();
    let setup =
        ResponseSetup::from_weights(scene.overload.f0, scene.mean_weight(), vec![0.5, 1.0], PAPER_WINDOW_OVER_Z);
    let Some(&tag) = overload_points(w.grains(), w.width(), 6.0 * scene.mean_diameter()).first() else {
        return Stage { status: "refused".into(), cause: "no surface grain".into(), steps: 0, wall_s: 0.0 };
    };
    let reference = match prepare_reference(w, scene, &setup) {
        Ok(r) => r,
        Err(e) => return Stage::of_error(&e, 0, t0.elapsed().as_secs_f64()),
    };
    match respond_point(&reference, &setup, tag) {
        Ok((p, _)) => Stage { status: "static".into(), cause: String::new(), steps: p.steps, wall_s: p.wall_s },
        Err(e) => Stage::of_error(&e, 0, t0.elapsed().as_secs_f64()),
    }
}

/// Runs one cell on `preset` (realization `seed`).
pub fn run_cell(preset: &Scene, cell: &Cell, seed: u64) -> CellResult {
    let scene = cell_scene(preset, cell);
    let t0 = Instant::now();
    let mut layer = match Layer::prepare(&scene, seed) {
        Ok(l) => l,
        Err(e) => {
            let deposit = Stage { status: "refused".into(), cause: e.to_string(), steps: 0, wall_s: 0.0 };
            return CellResult { cell: cell.clone(), deposit, energy_rise: 0.0, response: Stage::skipped() };
        }
    };
    let (result, steps, energy_rise) = with_world!(&mut layer.world, w => deposit_watched(w, &scene));
    let wall_s = t0.elapsed().as_secs_f64();
    let deposit = match &result {
        Ok(_) => Stage { status: "static".into(), cause: String::new(), steps, wall_s },
        Err(e) => Stage::of_error(e, steps, wall_s),
    };
    let response =
        if result.is_ok() { with_world!(layer.world, w => respond_first(w, &scene)) } else { Stage::skipped() };
    CellResult { cell: cell.clone(), deposit, energy_rise, response }
}

/// What `granresp stability` wrote.
#[derive(Clone, Debug, Serialize)]
pub struct StabilitySummary {
    /// The preset the cells vary.
    pub preset: String,
    /// The design, in words.
    pub design: String,
    /// Cells whose deposition and response both ended static.
    pub stable: usize,
    /// Cells refused by validation.
    pub refused: usize,
    /// Cells that blew up (deposition or response).
    pub blew_up: usize,
    /// Cells that ran out of steps.
    pub not_static: usize,
    /// Wall time of the whole matrix (s).
    pub wall_s: f64,
    /// Every cell.
    pub cells: Vec<CellResult>,
}

/// The class of a cell in the figure and the counts: 0 stable, 1 not static, 2 blew up,
/// 3 refused.
fn class(r: &CellResult) -> usize {
    let stages = [&r.deposit, &r.response];
    if stages.iter().any(|s| s.status == "refused") {
        3
    } else if stages.iter().any(|s| s.status == "blew up") {
        2
    } else if stages.iter().all(|s| s.status == "static") {
        0
    } else {
        1
    }
}

const CSV_HEADER: &str = "block,kn,kt_over_kn,r_ratio,mu,zeta,f0_weights,dt,deposit,deposit_steps,deposit_wall_s,energy_rise,response,response_steps,response_wall_s,cause\n";

/// The table: one row per cell, the cause quoted (CSV, double quotes doubled).
pub fn stability_csv(results: &[CellResult], kt_over_kn: f64) -> String {
    let mut s = String::from(CSV_HEADER);
    for r in results {
        let c = &r.cell;
        let cause = if r.deposit.cause.is_empty() { &r.response.cause } else { &r.deposit.cause };
        let _ = writeln!(
            s,
            "{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{},{},{:.3},{:.3e},{},{},{:.3},\"{}\"",
            c.block,
            c.kn,
            kt_over_kn,
            c.r_ratio,
            c.mu,
            c.zeta,
            c.f0_weights,
            c.dt,
            r.deposit.status,
            r.deposit.steps,
            r.deposit.wall_s,
            r.energy_rise,
            r.response.status,
            r.response.steps,
            r.response.wall_s,
            cause.replace('"', "\"\"")
        );
    }
    s
}

/// The heat map's rows: one per design block (the kn x F0 map one per F0), each cell
/// labelled with its varied value and the steps of its deposition + response.
fn grid_rows(results: &[CellResult]) -> Vec<GridRow> {
    let mut rows: Vec<GridRow> = Vec::new();
    for r in results {
        let c = &r.cell;
        let (label, value) = match c.block.as_str() {
            "kn" => ("kn".to_string(), format!("kn {:.0e}", c.kn)),
            "r_ratio" => ("Rmax/Rmin".to_string(), format!("ratio {}", c.r_ratio)),
            "mu" => ("mu".to_string(), format!("mu {}", c.mu)),
            "zeta" => ("zeta".to_string(), format!("zeta {}", c.zeta)),
            "f0" => ("F0 (weights)".to_string(), format!("F0 {}", c.f0_weights)),
            "kn x f0" => (format!("kn x F0 = {}", c.f0_weights), format!("kn {:.0e}", c.kn)),
            other => (other.to_string(), if c.dt > 0.0 { format!("dt {}", c.dt) } else { "paper".into() }),
        };
        let steps = r.deposit.steps + r.response.steps;
        let cell = GridCell { text: format!("{value}\n{steps:.1e} st").replace("e0 st", " st"), class: class(r) };
        match rows.iter_mut().find(|row| row.label == label) {
            Some(row) => row.cells.push(cell),
            None => rows.push(GridRow { label, cells: vec![cell] }),
        }
    }
    rows
}

/// Runs the matrix of [`design`] on `preset_name` (seed 1) and writes `stability.csv`,
/// `summary.json` and the heat map `stability.svg/.png` into `out`.
pub fn run_stability(
    preset_name: &str,
    quick: bool,
    out: &Path,
    observer: &dyn StudyObserver,
) -> Result<StabilitySummary> {
    let preset = Scene::preset(preset_name)?;
    let cells = design(quick);
    let claim = claim_out_dir(out, false)?;
    let start = Instant::now();
    observer.items(&format!("stability {preset_name}"), cells.len() as u64);
    let results: Vec<CellResult> = cells
        .iter()
        .map(|c| {
            let r = run_cell(&preset, c, 1);
            observer.item_done();
            r
        })
        .collect();
    observer.items_done();
    let count = |k: usize| results.iter().filter(|r| class(r) == k).count();
    let summary = StabilitySummary {
        preset: preset_name.into(),
        design: if quick {
            "quick: the paper point, kn = 1e2, F0 = 1000 weights, numerics.dt = 1".into()
        } else {
            "each axis alone around the paper point (kn 1e2-1e7, Rmax/Rmin 1-10, mu 0-10, zeta 0-5, F0 1-1000 weights), the kn x F0 map, numerics.dt = 1".into()
        },
        stable: count(0),
        not_static: count(1),
        blew_up: count(2),
        refused: count(3),
        wall_s: start.elapsed().as_secs_f64(),
        cells: results,
    };
    write_text(&out.join("stability.csv"), &stability_csv(&summary.cells, preset.contact.kt / preset.contact.kn))?;
    write_json(&out.join("summary.json"), &summary)?;
    let title = format!(
        "stability on {preset_name}: {} stable, {} not static, {} blew up, {} refused (cell: value, steps)",
        summary.stable, summary.not_static, summary.blew_up, summary.refused
    );
    outcome_grid(
        &out.join("stability"),
        &title,
        &grid_rows(&summary.cells),
        &["static (both)", "not static", "blew up", "refused"],
    )?;
    claim.commit("stability")?;
    Ok(summary)
}
