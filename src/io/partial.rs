//! Partial checkpoints: the state of a run that has not finished, so that it continues
//! bit-identically after a kill, a signal or an exhausted step budget. A versioned,
//! checksummed container (the same checks and messages as [`crate::io::checkpoint`]) holding
//! a kind, a complete layer checkpoint image (format version 1: scene, seed, random stream,
//! world) and a kind-specific section: the run to equilibrium's [`RunState`] and the length of
//! its `log.csv` at the checkpoint, or a finished response point's outcome.
//!
//! Layout (little endian): magic `GRANRESP-PART\0\0\0` (16 bytes), format version (u32),
//! payload length (u64), CRC-32 of the payload (u32), payload = kind (length-prefixed UTF-8),
//! layer image (length-prefixed), section (length-prefixed).

use crate::engine::{Friction, World};
use crate::io::atomic::write_atomic;
use crate::io::checkpoint::{
    CheckpointError, Reader, Realization, checked_payload, container, from_bytes, image_bytes, put_bytes, put_f64,
    put_u64, to_bytes,
};
use crate::io::input_file::read_checkpoint_bytes;
use crate::protocol::statics::StaticSolve;
use crate::protocol::{Criteria, Layer, Outcome, RunState};
use std::path::Path;

const MAGIC: &[u8; 16] = b"GRANRESP-PART\0\0\0";
/// Partial checkpoint format version written by this build.
pub const PARTIAL_VERSION: u32 = 1;

/// A run to equilibrium stopped at a test boundary.
#[derive(Clone, Debug)]
pub struct PartialRun {
    /// What the run is (`deposit`, `reference`, `point-run`: a response point after its ramp, `run`: plain dynamics).
    pub kind: String,
    /// The layer being relaxed.
    pub layer: Layer,
    /// The run's state besides the world.
    pub run: RunState,
    /// Bytes of the run's `log.csv` at the checkpoint (header included).
    pub log_len: u64,
}

/// True when `bytes` start like a partial checkpoint (its magic bytes).
pub fn is_partial(bytes: &[u8]) -> bool {
    bytes.len() >= 16 && &bytes[..16] == MAGIC
}

fn put_u32(p: &mut Vec<u8>, v: u32) {
    p.extend_from_slice(&v.to_le_bytes());
}

fn u32_of(r: &mut Reader) -> Option<u32> {
    Some(u32::from_le_bytes(r.take(4)?.try_into().ok()?))
}

fn put_criteria(p: &mut Vec<u8>, c: &Criteria) {
    put_u64(p, c.contacts_changed);
    put_u64(p, c.sliding_contacts);
    put_f64(p, c.bottom_force_rel_error);
    put_u32(p, c.min_contacts);
    put_f64(p, c.kinetic_energy_per_grain);
    p.push(u8::from(c.all_hold));
}

fn criteria_of(r: &mut Reader) -> Option<Criteria> {
    Some(Criteria {
        contacts_changed: r.u64()?,
        sliding_contacts: r.u64()?,
        bottom_force_rel_error: r.f64()?,
        min_contacts: u32_of(r)?,
        kinetic_energy_per_grain: r.f64()?,
        all_hold: r.take(1)?[0] == 1,
    })
}

fn put_solve(p: &mut Vec<u8>, s: &Option<StaticSolve>) {
    match s {
        None => p.push(0),
        Some(s) => {
            p.push(1);
            put_u32(p, s.iterations);
            put_u32(p, s.factorizations);
            put_f64(p, s.residual_before);
            put_f64(p, s.residual_after);
            put_f64(p, s.max_displacement);
            put_u32(p, s.contact_changes);
        }
    }
}

fn solve_of(r: &mut Reader) -> Option<Option<StaticSolve>> {
    Some(match r.take(1)?[0] {
        0 => None,
        1 => Some(StaticSolve {
            iterations: u32_of(r)?,
            factorizations: u32_of(r)?,
            residual_before: r.f64()?,
            residual_after: r.f64()?,
            max_displacement: r.f64()?,
            contact_changes: u32_of(r)?,
        }),
        _ => return None,
    })
}

fn put_refusals(p: &mut Vec<u8>, refusals: &[(u64, String)]) {
    put_u64(p, refusals.len() as u64);
    for (step, why) in refusals {
        put_u64(p, *step);
        put_bytes(p, why.as_bytes());
    }
}

fn refusals_of(r: &mut Reader) -> Option<Vec<(u64, String)>> {
    let n = r.u64()?;
    // Each refusal takes at least 16 bytes: a count beyond the payload is a lie.
    if n > (r.b.len() / 16) as u64 {
        return None;
    }
    (0..n).map(|_| Some((r.u64()?, String::from_utf8(r.bytes()?.to_vec()).ok()?))).collect()
}

fn put_run(p: &mut Vec<u8>, s: &RunState) {
    put_u64(p, s.first_step);
    put_f64(p, s.energy_bound);
    match &s.previous_contacts {
        None => p.push(0),
        Some(keys) => {
            p.push(1);
            put_u64(p, keys.len() as u64);
            for &k in keys {
                put_u64(p, k);
            }
        }
    }
    put_u32(p, s.quiet_needed);
    put_u32(p, s.quiet);
    put_u32(p, s.tries);
    put_f64(p, s.force_tol);
    put_solve(p, &s.accepted);
    put_refusals(p, &s.refusals);
    put_f64(p, s.wall_before_s);
}

fn run_of(r: &mut Reader) -> Option<RunState> {
    let first_step = r.u64()?;
    let energy_bound = r.f64()?;
    let previous_contacts = match r.take(1)?[0] {
        0 => None,
        1 => {
            let n = r.u64()?;
            if n > (r.b.len() / 8) as u64 {
                return None;
            }
            Some((0..n).map(|_| r.u64()).collect::<Option<Vec<u64>>>()?)
        }
        _ => return None,
    };
    Some(RunState {
        first_step,
        energy_bound,
        previous_contacts,
        quiet_needed: u32_of(r)?,
        quiet: u32_of(r)?,
        tries: u32_of(r)?,
        force_tol: r.f64()?,
        accepted: solve_of(r)?,
        refusals: refusals_of(r)?,
        wall_before_s: r.f64()?,
    })
}

fn partial_bytes(kind: &str, image: &[u8], section: &[u8]) -> Vec<u8> {
    let mut p = Vec::new();
    put_bytes(&mut p, kind.as_bytes());
    put_bytes(&mut p, image);
    put_bytes(&mut p, section);
    container(MAGIC, PARTIAL_VERSION, &p)
}

/// Parses a partial checkpoint into its kind, layer and section bytes.
fn parts<'a>(bytes: &'a [u8], name: &str) -> Result<(String, Layer, &'a [u8]), CheckpointError> {
    let payload = checked_payload(bytes, name, MAGIC, PARTIAL_VERSION)?;
    let bad = |what: &str| CheckpointError::Inconsistent { path: name.to_string(), what: what.to_string() };
    let mut r = Reader { b: payload, at: 0 };
    let kind = String::from_utf8(r.bytes().ok_or_else(|| bad("kind"))?.to_vec()).map_err(|_| bad("kind"))?;
    let layer = from_bytes(r.bytes().ok_or_else(|| bad("layer image"))?, name)?;
    let section = r.bytes().ok_or_else(|| bad("run state"))?;
    if r.at != payload.len() {
        return Err(bad("trailing bytes after the run state"));
    }
    Ok((kind, layer, section))
}

/// Writes the partial checkpoint of a run atomically (temporary file, sync, rename).
pub fn save_run(path: &Path, kind: &str, layer: &Layer, run: &RunState, log_len: u64) -> std::io::Result<()> {
    write_atomic(path, &partial_bytes(kind, &to_bytes(layer), &run_section(run, log_len)))
}

/// [`save_run`] for a layer given by its parts: a realization and the world `w` (for a run
/// that holds its world borrowed).
pub fn save_run_of<F: Friction>(
    path: &Path,
    kind: &str,
    layer: Realization,
    w: &World<F>,
    run: &RunState,
    log_len: u64,
) -> std::io::Result<()> {
    let image = image_bytes(layer, w);
    write_atomic(path, &partial_bytes(kind, &image, &run_section(run, log_len)))
}

fn run_section(run: &RunState, log_len: u64) -> Vec<u8> {
    let mut section = Vec::new();
    put_run(&mut section, run);
    put_u64(&mut section, log_len);
    section
}

/// Parses partial-checkpoint bytes of a run; `name` is used in error messages.
pub fn run_from_bytes(bytes: &[u8], name: &str) -> Result<PartialRun, CheckpointError> {
    let (kind, layer, section) = parts(bytes, name)?;
    let bad = |what: &str| CheckpointError::Inconsistent { path: name.to_string(), what: what.to_string() };
    let mut r = Reader { b: section, at: 0 };
    let run = run_of(&mut r).ok_or_else(|| bad("run state"))?;
    let log_len = r.u64().ok_or_else(|| bad("log length"))?;
    if r.at != section.len() || kind == "point" || kind == "run" {
        return Err(bad("not the checkpoint of a run to equilibrium"));
    }
    Ok(PartialRun { kind, layer, run, log_len })
}

/// Reads the partial checkpoint of a run.
pub fn load_run(path: &Path) -> Result<PartialRun, CheckpointError> {
    let name = path.display().to_string();
    let bytes = read_checkpoint_bytes(path).map_err(|source| CheckpointError::Io { path: name.clone(), source })?;
    run_from_bytes(&bytes, &name)
}

/// Writes a finished response point atomically: the loaded layer and what its run did
/// (`x0` and the profiles are measured again from the loaded layer when it is read back).
pub fn save_point(path: &Path, loaded: &Layer, tag: u32, outcome: &Outcome) -> std::io::Result<()> {
    let mut s = Vec::new();
    put_u32(&mut s, tag);
    put_u64(&mut s, outcome.steps);
    put_f64(&mut s, outcome.wall_s);
    put_criteria(&mut s, &outcome.criteria);
    put_solve(&mut s, &outcome.static_solve);
    put_refusals(&mut s, &outcome.static_refusals);
    write_atomic(path, &partial_bytes("point", &to_bytes(loaded), &s))
}

/// Reads a finished response point: the loaded layer, the tag and the run's outcome.
pub fn load_point(path: &Path) -> Result<(Layer, u32, Outcome), CheckpointError> {
    let name = path.display().to_string();
    let bytes = read_checkpoint_bytes(path).map_err(|source| CheckpointError::Io { path: name.clone(), source })?;
    let (kind, layer, section) = parts(&bytes, &name)?;
    let bad = |what: &str| CheckpointError::Inconsistent { path: name.clone(), what: what.to_string() };
    if kind != "point" {
        return Err(bad("not the checkpoint of a response point"));
    }
    let mut r = Reader { b: section, at: 0 };
    let tag = u32_of(&mut r).ok_or_else(|| bad("tag"))?;
    let steps = r.u64().ok_or_else(|| bad("steps"))?;
    let wall_s = r.f64().ok_or_else(|| bad("wall time"))?;
    let criteria = criteria_of(&mut r).ok_or_else(|| bad("criteria"))?;
    let static_solve = solve_of(&mut r).ok_or_else(|| bad("static solve"))?;
    let static_refusals = refusals_of(&mut r).ok_or_else(|| bad("refusals"))?;
    if r.at != section.len() {
        return Err(bad("trailing bytes after the point"));
    }
    Ok((layer, tag, Outcome { criteria, steps, wall_s, static_solve, static_refusals }))
}

/// Where a plain run of explicit grains (`granresp run`) stands at a checkpoint, besides its
/// world: its step budget, the interval of its energy and criteria lines, and the lengths of
/// `energy.csv` and `log.csv` at the checkpoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlainRun {
    /// Steps the run is asked for, from step 0.
    pub steps: u64,
    /// Steps between two lines of `energy.csv` and `log.csv`.
    pub energy_every: u64,
    /// Bytes of `energy.csv` at the checkpoint.
    pub energy_len: u64,
    /// Bytes of `log.csv` at the checkpoint.
    pub log_len: u64,
}

/// Writes the partial checkpoint of a plain run atomically: the layer (a realization and
/// the world `w`), the run state whose `previous_contacts` the criteria lines continue
/// from, and where the run stands.
pub fn save_plain<F: Friction>(
    path: &Path,
    layer: Realization,
    w: &World<F>,
    run: &RunState,
    plain: &PlainRun,
) -> std::io::Result<()> {
    let mut section = Vec::new();
    put_run(&mut section, run);
    for v in [plain.steps, plain.energy_every, plain.energy_len, plain.log_len] {
        put_u64(&mut section, v);
    }
    write_atomic(path, &partial_bytes("run", &image_bytes(layer, w), &section))
}

/// Reads the partial checkpoint of a plain run: the layer, the run state and where it stands.
pub fn load_plain(path: &Path) -> Result<(Layer, RunState, PlainRun), CheckpointError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io { path: name.clone(), source })?;
    let (kind, layer, section) = parts(&bytes, &name)?;
    let bad = |what: &str| CheckpointError::Inconsistent { path: name.clone(), what: what.to_string() };
    if kind != "run" {
        return Err(bad(&format!("the partial checkpoint of a {kind} run, not of a plain run (granresp run)")));
    }
    let mut r = Reader { b: section, at: 0 };
    let run = run_of(&mut r).ok_or_else(|| bad("run state"))?;
    let mut next = |what: &str| r.u64().ok_or_else(|| bad(what));
    let plain = PlainRun {
        steps: next("steps")?,
        energy_every: next("energy interval")?,
        energy_len: next("energy.csv length")?,
        log_len: next("log.csv length")?,
    };
    if r.at != section.len() {
        return Err(bad("trailing bytes after the run state"));
    }
    Ok((layer, run, plain))
}
