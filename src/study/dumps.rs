//! The visualisation dumps of a response study: the loaded run of its first point, run
//! again from the reference with a [`Dumper`] watching every step (the run is deterministic,
//! so it is the run whose response `points.csv` reports), with every contact's change of
//! `f_n` against the reference. The first frame is the unloaded reference.

use crate::engine::{Friction, Tag};
use crate::io::dump::{DumpOptions, Dumper};
use crate::io::frame::reference_forces;
use crate::response::overload::{Reference, ResponseSetup, load_and_relax};
use crate::response::study::AnyReference;
use anyhow::{Context, Result};
use std::path::Path;

/// Writes the frames `dump` asks for of the loaded run of grain `tag` on `reference` into
/// `out/dump/` (nothing when `dump` is off).
pub fn dump_point(
    reference: &AnyReference,
    setup: &ResponseSetup,
    tag: Tag,
    dump: &DumpOptions,
    out: &Path,
) -> Result<()> {
    if !dump.is_on() {
        return Ok(());
    }
    match reference {
        AnyReference::Frictional(r) => dump_run(r, setup, tag, dump, out),
        AnyReference::Frictionless(r) => dump_run(r, setup, tag, dump, out),
    }
}

fn dump_run<F: Friction>(
    r: &Reference<F>,
    setup: &ResponseSetup,
    tag: Tag,
    dump: &DumpOptions,
    out: &Path,
) -> Result<()> {
    let mut w = r.world.clone();
    let mut dumper = Dumper::start(dump, out, &w, Some(reference_forces(&r.world)))?;
    load_and_relax(&mut w, &r.tolerances, r.ramp_steps, &[(tag, setup.f0)], Some(&mut |w| dumper.after_step(w)))
        .with_context(|| format!("the dumped run of point {tag}"))?;
    dumper.finish(&w)
}
