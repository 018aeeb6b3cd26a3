//! Visualisation dumps of a run (`--dump-every N --dump vtk,xyz`): a [`Dumper`] that the runs
//! call instead of `World::run`, which writes a frame of the world at the start (of a run that
//! continues another: only at a multiple of `N`), at every step that is a multiple of `N` and
//! at the end, into `<out>/dump/`:
//!
//! - `grains-<step>.vtp` and `contacts-<step>.vtp` (VTK XML PolyData, [`crate::io::vtk`]) and
//!   `series.pvd`, the collection of every frame with its time, which ParaView opens as one
//!   time series (rewritten every [`PVD_EVERY`] frames and at the end);
//! - `grains-<step>.xyz` (extended XYZ for OVITO, [`crate::io::xyz`]).
//!
//! `<step>` is the world's step count, zero-padded to 10 digits (so `grains-*.xyz` sorts in
//! time order), and a frame's time is `step * dt`. Dumping only reads the world: the run's
//! steps, and so every other output, are the same bits with and without it (the steps are run
//! in pieces that end at the frames, and a run in pieces is the run in one piece). When off,
//! [`Dumper::run`] is `World::run`.

use crate::engine::{Friction, World};
use crate::io::atomic::write_atomic;
use crate::io::frame::{Frame, ReferenceForces};
use crate::io::vtk::{CollectionEntry, collection_pvd, contacts_vtp, grains_vtp};
use crate::io::xyz::xyz_string;
use std::path::{Path, PathBuf};

/// The folder of the dumps inside a run's output folder.
pub const DUMP_DIR: &str = "dump";

/// The collection is rewritten after this many new frames (and at the end), so that a run
/// that is stopped still leaves a usable one, at a cost linear in the number of frames.
pub const PVD_EVERY: usize = 100;

/// A bad `--dump` or `--dump-every`: one line naming the option.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct DumpOptionError(pub String);

/// What `--dump-every N --dump vtk,xyz` asks for; `every = 0` is no dump.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DumpOptions {
    /// Steps between two frames (0: off).
    pub every: u64,
    /// Write the `.vtp` frames and `series.pvd`.
    pub vtk: bool,
    /// Write the `.xyz` frames.
    pub xyz: bool,
}

impl DumpOptions {
    /// The options of the command line: `--dump-every N` (at least 1) turns dumping on, in
    /// the formats of `--dump` (a comma list of `vtk`, `xyz`; both when absent). `--dump`
    /// without `--dump-every` is refused.
    pub fn parse(every: Option<u64>, formats: Option<&str>) -> Result<DumpOptions, DumpOptionError> {
        let Some(every) = every else {
            return match formats {
                Some(f) => Err(DumpOptionError(format!("--dump {f}: needs --dump-every N (steps between frames)"))),
                None => Ok(DumpOptions::default()),
            };
        };
        if every == 0 {
            return Err(DumpOptionError("--dump-every: must be at least 1 step, got 0".into()));
        }
        let mut o = DumpOptions { every, vtk: formats.is_none(), xyz: formats.is_none() };
        for f in formats.unwrap_or("").split(',').map(str::trim).filter(|f| !f.is_empty() || formats.is_some()) {
            match f {
                "vtk" => o.vtk = true,
                "xyz" => o.xyz = true,
                other => {
                    return Err(DumpOptionError(format!("--dump: unknown format '{other}' (known: vtk, xyz)")));
                }
            }
        }
        Ok(o)
    }

    /// True when frames are written.
    pub fn is_on(&self) -> bool {
        self.every > 0 && (self.vtk || self.xyz)
    }
}

/// Writes the frames of one run (see the module doc). Write errors are kept and returned by
/// [`Dumper::finish`], so that it can sit inside the step loops, which return nothing.
pub struct Dumper {
    opts: DumpOptions,
    dir: PathBuf,
    /// Step and time of every frame in the collection.
    frames: Vec<(u64, f64)>,
    /// Frames in the collection when it was last written.
    in_pvd: usize,
    reference: Option<ReferenceForces>,
    error: Option<anyhow::Error>,
}

/// The frame file name of `step` with this prefix and extension.
fn frame_name(prefix: &str, step: u64, ext: &str) -> String {
    format!("{prefix}-{step:010}.{ext}")
}

impl Dumper {
    /// A dumper that writes nothing.
    pub fn off() -> Dumper {
        Dumper {
            opts: DumpOptions::default(),
            dir: PathBuf::new(),
            frames: Vec::new(),
            in_pvd: 0,
            reference: None,
            error: None,
        }
    }

    /// Starts the dumps of a run of `w` into `out/dump/` and writes its first frame; with
    /// `reference` (a response run), every contact carries its change of `f_n`. A run that
    /// continues an earlier one (a resumed deposition) keeps the `.vtp` frames before its
    /// first step in the collection, and writes its first frame only at a multiple of `N`, so
    /// that it ends with the frames and collection of a run that was not stopped.
    pub fn start<F: Friction>(
        opts: &DumpOptions,
        out: &Path,
        w: &World<F>,
        reference: Option<ReferenceForces>,
    ) -> anyhow::Result<Dumper> {
        if !opts.is_on() {
            return Ok(Dumper::off());
        }
        let dir = out.join(DUMP_DIR);
        std::fs::create_dir_all(&dir).map_err(|e| anyhow::anyhow!("{}: cannot create: {e}", dir.display()))?;
        let mut frames = Vec::new();
        if opts.vtk {
            let listed = listed_times(&dir.join("series.pvd"));
            for entry in std::fs::read_dir(&dir).map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", dir.display()))? {
                let name = entry?.file_name().to_string_lossy().into_owned();
                let step =
                    name.strip_prefix("grains-").and_then(|r| r.strip_suffix(".vtp")).and_then(|s| s.parse().ok());
                if let Some(step) = step.filter(|&s: &u64| s < w.step_count()) {
                    // The time the collection gave it (rewritten at every partial checkpoint);
                    // a frame it does not list is at the world's present time step.
                    let time = listed.get(&name).copied().unwrap_or(step as f64 * w.dt() + w.time_offset());
                    frames.push((step, time));
                }
            }
            frames.sort_by_key(|f| f.0);
        }
        // A continued run's first frame is the one the interrupted run would have written (if any).
        let first = frames.is_empty() || w.step_count().is_multiple_of(opts.every);
        let mut d = Dumper { opts: *opts, dir, frames, in_pvd: 0, reference, error: None };
        if first {
            d.frame(w);
        }
        Ok(d)
    }

    /// Runs `n` steps of `w`, writing a frame at every multiple of `N` on the way.
    pub fn run<F: Friction>(&mut self, w: &mut World<F>, n: u64) {
        if !self.opts.is_on() {
            w.run(n);
            return;
        }
        let mut left = n;
        while left > 0 {
            let k = (self.opts.every - w.step_count() % self.opts.every).min(left);
            w.run(k);
            left -= k;
            self.after_step(w);
        }
    }

    /// Writes a frame when the step of `w` is a multiple of `N` (for runs that step one at a time).
    pub fn after_step<F: Friction>(&mut self, w: &World<F>) {
        if self.opts.is_on() && w.step_count().is_multiple_of(self.opts.every) {
            self.frame(w);
        }
    }

    /// Writes the last frame (unless the last one written is of this step) and the
    /// collection, and returns the first write error of the run.
    pub fn finish<F: Friction>(mut self, w: &World<F>) -> anyhow::Result<()> {
        if self.opts.is_on() {
            if self.frames.last().map(|f| f.0) != Some(w.step_count()) {
                self.frame(w);
            }
            if self.error.is_none() {
                self.write_collection();
            }
        }
        self.error.map_or(Ok(()), Err)
    }

    /// Writes the frame of `w` now (after the first error, nothing more).
    fn frame<F: Friction>(&mut self, w: &World<F>) {
        if self.error.is_some() {
            return;
        }
        let frame = Frame::of(w, self.reference.as_ref());
        let mut files: Vec<(String, String)> = Vec::new();
        if self.opts.vtk {
            files.push((frame_name("grains", frame.step, "vtp"), grains_vtp(&frame)));
            files.push((frame_name("contacts", frame.step, "vtp"), contacts_vtp(&frame)));
        }
        if self.opts.xyz {
            files.push((frame_name("grains", frame.step, "xyz"), xyz_string(&frame)));
        }
        for (name, text) in files {
            let path = self.dir.join(name);
            if let Err(e) = write_atomic(&path, text.as_bytes()) {
                self.error = Some(anyhow::anyhow!("{}: cannot write: {e}", path.display()));
                return;
            }
        }
        self.frames.retain(|f| f.0 != frame.step);
        self.frames.push((frame.step, frame.time));
        if self.frames.len() >= self.in_pvd + PVD_EVERY {
            self.write_collection();
        }
    }

    /// Rewrites `series.pvd` if frames were written since its last rewrite (before a
    /// partial checkpoint is saved: a resumed run reads its earlier frames' times there).
    pub fn sync_collection(&mut self) {
        if self.opts.is_on() && self.error.is_none() && self.frames.len() != self.in_pvd {
            self.write_collection();
        }
    }

    /// Writes `series.pvd` with every frame so far.
    fn write_collection(&mut self) {
        if !self.opts.vtk {
            return;
        }
        let entries: Vec<CollectionEntry> = self
            .frames
            .iter()
            .map(|&(step, time)| CollectionEntry {
                time,
                grains: frame_name("grains", step, "vtp"),
                contacts: frame_name("contacts", step, "vtp"),
            })
            .collect();
        let path = self.dir.join("series.pvd");
        match write_atomic(&path, collection_pvd(&entries).as_bytes()) {
            Ok(()) => self.in_pvd = self.frames.len(),
            Err(e) => self.error = Some(anyhow::anyhow!("{}: cannot write: {e}", path.display())),
        }
    }
}

/// The time of every grains frame listed in the collection at `path` (written by
/// [`crate::io::vtk::collection_pvd`]), by file name; empty when there is none.
fn listed_times(path: &Path) -> std::collections::HashMap<String, f64> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let attr = |line: &str, key: &str| -> Option<String> {
        let start = line.find(&format!("{key}=\""))? + key.len() + 2;
        Some(line[start..].split('"').next()?.to_string())
    };
    text.lines()
        .filter(|l| attr(l, "part").as_deref() == Some("0"))
        .filter_map(|l| Some((attr(l, "file")?, attr(l, "timestep")?.parse().ok()?)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_parse_and_refuse_with_the_option_named() {
        assert!(!DumpOptions::parse(None, None).unwrap().is_on());
        assert_eq!(DumpOptions::parse(Some(50), None).unwrap(), DumpOptions { every: 50, vtk: true, xyz: true });
        assert_eq!(DumpOptions::parse(Some(5), Some("xyz")).unwrap(), DumpOptions { every: 5, vtk: false, xyz: true });
        assert_eq!(
            DumpOptions::parse(Some(5), Some("vtk, xyz")).unwrap(),
            DumpOptions { every: 5, vtk: true, xyz: true }
        );
        let e = DumpOptions::parse(Some(5), Some("vtk,pdb")).unwrap_err().0;
        assert_eq!(e, "--dump: unknown format 'pdb' (known: vtk, xyz)");
        assert!(DumpOptions::parse(Some(0), None).unwrap_err().0.starts_with("--dump-every: must be at least 1"));
        assert!(DumpOptions::parse(None, Some("vtk")).unwrap_err().0.contains("needs --dump-every"));
        assert!(DumpOptions::parse(Some(5), Some("")).unwrap_err().0.contains("unknown format ''"));
    }
}
