//! Layers in and out of LAMMPS: [`import_lammps`] reads a 2D granular data file, relaxes it
//! to the deposition criteria and writes a layer folder like `deposit`'s (so `respond` works
//! on it); [`export_lammps`] writes a layer (or a scene and a grain table) as `data.lmp` and
//! the `in.granresp` that runs it in LAMMPS ([`crate::io::lammps`]), with the `scene.toml`
//! and `grains.csv` that run the same start in granresp.

use super::deposit::{DepositSource, RunOutputs, deposit};
use super::{CheckpointPolicy, StudyObserver, make_out_dir, read_scene, write_text};
use crate::io::checkpoint;
use crate::io::dump::DumpOptions;
use crate::io::grain_table::{grain_table_string, read_grain_table};
use crate::io::lammps::{LammpsPair, data_string, input_script, parse_data};
use crate::io::provenance::Provenance;
use crate::protocol::grain_check::{check_overlaps, fit_to_scene};
use crate::protocol::layer::Layer;
use crate::protocol::realization_rng;
use crate::scene::Scene;
use crate::with_world;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// The seed recorded for an imported layer (its random stream is never drawn from).
pub const IMPORT_SEED: u64 = 0;

/// `layer.n_rows` and `layer.n_cols` for `mobile` grains that did not come from a grid: the
/// factor pair `n_rows * n_cols = mobile` nearest to the paper's `n_cols = 4 n_rows` (only the
/// product, the number of mobile grains, is used by a layer of explicit grains).
pub fn grid_of(mobile: usize) -> (usize, usize) {
    let mut best = (1, mobile.max(1));
    for rows in 1..=mobile.max(1) {
        if rows * rows > mobile {
            break;
        }
        if mobile.is_multiple_of(rows) {
            let cols = mobile / rows;
            let off = |(r, c): (usize, usize)| (c as f64 / r as f64 / 4.0).ln().abs();
            if off((rows, cols)) < off(best) {
                best = (rows, cols);
            }
        }
    }
    best
}

/// What `granresp import` was given.
#[derive(Clone, Debug)]
pub struct ImportRequest {
    /// The LAMMPS data file.
    pub data: PathBuf,
    /// The scene (None: the paper's default scene).
    pub scene: Option<PathBuf>,
    /// Atom types that are fixed grains (the others are mobile).
    pub fixed_types: Vec<u32>,
}

/// The layer of a data file in the request's scene, checked (radii within the scene's range,
/// no initial overlap above the blow-up fraction), at step 0. The scene's `layer.width` becomes
/// the box's `xhi - xlo` (a scene that sets another width is refused), and `n_rows x n_cols`
/// the number of mobile grains ([`grid_of`]).
pub fn imported_layer(req: &ImportRequest) -> Result<Layer> {
    let name = req.data.display().to_string();
    let text = std::fs::read_to_string(&req.data).with_context(|| format!("{name}: cannot read"))?;
    let data = parse_data(&text, &name)?;
    anyhow::ensure!(!req.fixed_types.is_empty(), "--fixed-types: give at least one type");
    let records = data.records(&req.fixed_types);
    let mobile = records.iter().filter(|r| !r.fixed).count();
    let fixed = records.len() - mobile;
    let types = || req.fixed_types.iter().map(u32::to_string).collect::<Vec<_>>().join(",");
    anyhow::ensure!(
        fixed > 0,
        "{name}: no atom of the fixed types {} (--fixed-types): a layer needs a fixed bottom",
        types()
    );
    anyhow::ensure!(mobile > 0, "{name}: every atom is of a fixed type {} (--fixed-types): nothing to relax", types());
    let (mut scene, scene_name) = match &req.scene {
        Some(p) => (read_scene(p)?, p.display().to_string()),
        None => (Scene::default(), "the default scene".to_string()),
    };
    let width = data.x_range.1 - data.x_range.0;
    let w = scene.layer.width;
    anyhow::ensure!(
        w == 0.0 || (w - width).abs() <= 1e-12 * width,
        "{scene_name}: layer.width = {w:?}, but the box of {name} is {width:?} wide (xhi - xlo); set layer.width = 0 or the box's width"
    );
    scene.layer.width = width;
    (scene.layer.n_rows, scene.layer.n_cols) = grid_of(mobile);
    let records = fit_to_scene(&scene, &records).with_context(|| name.clone())?;
    check_overlaps(&scene, &records).with_context(|| name.clone())?;
    let layer =
        Layer::from_records(&scene, IMPORT_SEED, realization_rng(IMPORT_SEED), &records).with_context(|| scene_name)?;
    Ok(layer)
}

/// Imports the data file of `req`: relaxes it to the deposition criteria of its scene on
/// `threads` workers and writes what `deposit` writes into `out` (`layer.ckpt`, `grains.csv`,
/// `contacts.csv`, `log.csv`, `summary.json`; `partial.ckpt` while it runs, which
/// `granresp deposit --resume` continues).
#[allow(clippy::too_many_arguments)] // the options of one run; the groups have no other use
pub fn import_lammps(
    req: &ImportRequest,
    max_steps: Option<u64>,
    ckpt: CheckpointPolicy,
    dump: &DumpOptions,
    out: &Path,
    threads: usize,
    provenance: &Provenance,
    observer: &dyn StudyObserver,
) -> Result<RunOutputs> {
    let layer = imported_layer(req)?;
    let label = format!("import --lammps-data {}", req.data.display());
    deposit(&DepositSource::Layer(Box::new(layer), label), max_steps, ckpt, dump, out, threads, provenance, observer)
}

/// What `granresp export` exports.
#[derive(Clone, Debug)]
pub enum ExportSource {
    /// A layer checkpoint (`deposit`'s `layer.ckpt`). Its contact histories (tangential
    /// springs) are not in a data file: the LAMMPS run starts with them at zero.
    Checkpoint(PathBuf),
    /// A scene file (with `layer.width` set) and a grain table, as `granresp run` takes them.
    Grains {
        /// The scene.
        scene: PathBuf,
        /// The grain table.
        grains: PathBuf,
    },
}

/// The files an export writes, in order.
pub const EXPORT_FILES: [&str; 4] = ["data.lmp", "in.granresp", "scene.toml", "grains.csv"];

/// Writes `out/data.lmp` and `out/in.granresp` (LAMMPS, pair style `pair`) and `out/scene.toml`
/// (the scene, `layer.width` explicit) and `out/grains.csv` (the grains), so that
/// `granresp run --scene out/scene.toml --grains out/grains.csv` runs the same start, and
/// `granresp import --lammps-data FILE --scene out/scene.toml` reads a LAMMPS result back.
pub fn export_lammps(source: &ExportSource, pair: LammpsPair, out: &Path) -> Result<()> {
    let (layer, name) = match source {
        ExportSource::Checkpoint(p) => (checkpoint::load(p)?, p.display().to_string()),
        ExportSource::Grains { scene, grains } => {
            let s = read_scene(scene)?;
            anyhow::ensure!(
                s.layer.width > 0.0,
                "{}: layer.width: must be set (> 0) for explicit grains",
                scene.display()
            );
            let records = read_grain_table(grains)?;
            let records = fit_to_scene(&s, &records).with_context(|| grains.display().to_string())?;
            let layer = Layer::from_records(&s, IMPORT_SEED, realization_rng(IMPORT_SEED), &records)
                .with_context(|| scene.display().to_string())?;
            (layer, grains.display().to_string())
        }
    };
    let mut scene = layer.scene.clone();
    let (records, dt, width) = with_world!(&layer.world, w => (w.grains().records_by_tag(), w.dt(), w.width()));
    // The box of the layer (a compressed preparation's is narrower than its scene's).
    scene.layer.width = width;
    let script = input_script(&scene, dt, pair)?;
    let title = format!("granresp export of {name}: type 1 mobile, type 2 fixed, id = granresp id + 1");
    let data = data_string(&records, scene.layer.width, scene.grains.density, &title);
    let scene_text = toml::to_string(&scene).context("the scene does not serialise")?;
    make_out_dir(out)?;
    let texts = [data, script, scene_text, grain_table_string(&records)];
    for (file, text) in EXPORT_FILES.iter().zip(texts) {
        write_text(&out.join(file), &text)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::grid_of;

    #[test]
    fn grid_of_picks_the_factor_pair_nearest_four_to_one() {
        assert_eq!(grid_of(100), (5, 20));
        assert_eq!(grid_of(400), (10, 40));
        assert_eq!(grid_of(13), (1, 13));
        assert_eq!(grid_of(12), (2, 6));
    }
}
