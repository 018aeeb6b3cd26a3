//! Checkpoints: a versioned, checksummed binary image of a whole [`Layer`] (grains in
//! storage order, neighbour list, pair states, counters, scene, seed, random stream), written
//! atomically. Loading and continuing is bit-identical to not stopping.
//!
//! Layout (little endian): magic `GRANRESP-CKPT\0\0\0` (16 bytes), format version (u32),
//! payload length (u64), CRC-32 of the payload (u32), payload.
//!
//! Owns the byte format only: the state it stores is the engine's and the protocol's.

use crate::engine::network_modes::in_quarters;
use crate::engine::{AnyWorld, Friction, Grains, World, WorldState};
use crate::io::atomic::write_atomic;
use crate::io::input_file::read_checkpoint_bytes;
use crate::protocol::Layer;
use crate::scene::Scene;
use crate::scene::format::LEGACY_SETTLE_TIME_STEP_FACTOR;
use crate::scene::validate::memory_limit;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::Path;

const MAGIC: &[u8; 16] = b"GRANRESP-CKPT\0\0\0";
/// Checkpoint format version written by this build.
pub const CHECKPOINT_VERSION: u32 = 1;
const HEADER: usize = 16 + 4 + 8 + 4;

/// Why a checkpoint could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The checkpoint's file name.
        path: String,
        /// The underlying read error.
        source: std::io::Error,
    },
    /// The file does not start with the checkpoint magic bytes.
    #[error("{path}: not a granresp checkpoint (wrong magic bytes)")]
    Foreign {
        /// The checkpoint's file name.
        path: String,
    },
    /// The format version is not the one this build reads.
    #[error("{path}: checkpoint format version {found} is not supported (this build reads {supported})")]
    Version {
        /// The checkpoint's file name.
        path: String,
        /// The format version found in the header.
        found: u32,
        /// The version this build reads.
        supported: u32,
    },
    /// The file is shorter or longer than its header says.
    #[error("{path}: truncated checkpoint: {found} bytes, expected {expected}")]
    Truncated {
        /// The checkpoint's file name.
        path: String,
        /// The file's length in bytes.
        found: usize,
        /// The length in bytes the header asks for.
        expected: usize,
    },
    /// The payload's CRC-32 does not match the header's.
    #[error("{path}: corrupted checkpoint: checksum mismatch")]
    Corrupted {
        /// The checkpoint's file name.
        path: String,
    },
    /// The payload decodes to an impossible layer.
    #[error("{path}: inconsistent checkpoint: {what}")]
    Inconsistent {
        /// The checkpoint's file name.
        path: String,
        /// Which part of the payload is wrong.
        what: String,
    },
}

/// What a layer's image records besides its world: the scene, the seed and the stream.
#[derive(Clone, Copy)]
pub struct Realization<'a> {
    /// The layer's scene.
    pub scene: &'a Scene,
    /// The realization's seed.
    pub seed: u64,
    /// The realization's random stream.
    pub rng: &'a ChaCha8Rng,
}

impl Realization<'_> {
    /// The scene, seed and stream of `layer`.
    pub fn of(layer: &Layer) -> Realization<'_> {
        Realization { scene: &layer.scene, seed: layer.seed, rng: &layer.rng }
    }
}

/// Serialises a layer to checkpoint bytes.
pub fn to_bytes(layer: &Layer) -> Vec<u8> {
    crate::with_world!(&layer.world, w => image_bytes(Realization::of(layer), w))
}

/// The checkpoint bytes of a layer given by its parts (a realization and a world of either
/// kind), for a run that holds its world borrowed.
pub fn image_bytes<F: Friction>(r: Realization, w: &World<F>) -> Vec<u8> {
    let mut p = Vec::new();
    put_bytes(&mut p, toml::to_string(r.scene).expect("a scene always serialises").as_bytes());
    put_u64(&mut p, r.seed);
    p.extend_from_slice(&r.rng.get_seed());
    put_u64(&mut p, r.rng.get_stream());
    p.extend_from_slice(&r.rng.get_word_pos().to_le_bytes());
    put_f64(&mut p, w.dt());
    p.push(u8::from(F::ON));
    put_world(&mut p, w);
    // The box width, only where a preparation changed it (an isotropically compressed
    // layer), and after it the simulated time's offset, only where the time step changed
    // during the run (a deposition that settled at a coarser step, a response's world): every
    // other checkpoint keeps its bytes and takes its width from its scene and its time from
    // `step * dt`.
    let offset = w.time_offset();
    if w.width().to_bits() != r.scene.width().to_bits() || offset != 0.0 {
        put_f64(&mut p, w.width());
    }
    if offset != 0.0 {
        put_f64(&mut p, offset);
    }
    container(MAGIC, CHECKPOINT_VERSION, &p)
}

fn put_world<F: Friction>(p: &mut Vec<u8>, w: &World<F>) {
    let st = w.to_state();
    put_u64(p, st.step);
    for v in [st.rebuilds, st.sorts, st.rebuilds_since_sort, st.builds] {
        put_u64(p, v);
    }
    put_u64(p, st.tag.len() as u64);
    for col in &st.columns {
        for &v in col {
            put_f64(p, v);
        }
    }
    put_u32s(p, &st.tag);
    put_u32s(p, &st.offsets);
    put_u32s(p, &st.partner);
    put_u64(p, st.s.len() as u64);
    for &s in &st.s {
        put_f64(p, s);
    }
    put_bytes(p, &st.sliding);
    for &f in &st.f_n {
        put_f64(p, f);
    }
}

/// Writes a checkpoint atomically (temporary file, then rename).
pub fn save(layer: &Layer, path: &Path) -> std::io::Result<()> {
    write_atomic(path, &to_bytes(layer))
}

/// Reads a checkpoint file.
pub fn load(path: &Path) -> Result<Layer, CheckpointError> {
    let name = path.display().to_string();
    let bytes = read_checkpoint_bytes(path).map_err(|source| CheckpointError::Io { path: name.clone(), source })?;
    from_bytes(&bytes, &name)
}

/// Parses checkpoint bytes; `name` is used in error messages.
pub fn from_bytes(bytes: &[u8], name: &str) -> Result<Layer, CheckpointError> {
    let path = name.to_string();
    let payload = checked_payload(bytes, name, MAGIC, CHECKPOINT_VERSION)?;
    let bad = |what: &str| CheckpointError::Inconsistent { path: path.clone(), what: what.to_string() };
    let mut r = Reader { b: payload, at: 0 };
    let scene_text =
        String::from_utf8(r.bytes().ok_or_else(|| bad("scene"))?.to_vec()).map_err(|_| bad("scene is not UTF-8"))?;
    let mut params = Scene::from_toml(&scene_text).map_err(|e| bad(&format!("scene: {e}")))?;
    // Written before session 10, when the settling factor's default was 1 and left out.
    if !names_settle_factor(&scene_text) {
        params.scene.equilibrium.settle_time_step_factor = LEGACY_SETTLE_TIME_STEP_FACTOR;
    }
    let seed = r.u64().ok_or_else(|| bad("seed"))?;
    let rng_seed: [u8; 32] = r.take(32).ok_or_else(|| bad("rng"))?.try_into().unwrap();
    let stream = r.u64().ok_or_else(|| bad("rng stream"))?;
    let word_pos = u128::from_le_bytes(r.take(16).ok_or_else(|| bad("rng position"))?.try_into().unwrap());
    let mut rng = ChaCha8Rng::from_seed(rng_seed);
    rng.set_stream(stream);
    rng.set_word_pos(word_pos);
    let dt = r.f64().ok_or_else(|| bad("dt"))?;
    let mut dynamics = params.dynamics;
    // A deposition saved while it settles steps at a multiple q of its scene's step: a
    // quarter in (1, settle_time_step_factor], or that factor itself.
    if params.dynamics.dt().to_bits() != dt.to_bits() {
        let settling = params.scene.settling_steps().and_then(|(fine, factor)| {
            let q = dt / fine.dt;
            [in_quarters(q, f64::round), factor]
                .into_iter()
                .find(|&q| q > 1.0 && q <= factor && fine.scaled(q).dt.to_bits() == dt.to_bits())
                .map(|q| fine.scaled(q))
        });
        match settling {
            Some(step) => dynamics.time_step = step,
            None => return Err(bad("the time step differs from the one of its scene")),
        }
    }
    let frictional = r.take(1).ok_or_else(|| bad("friction flag"))?[0] == 1;
    let mut state = read_state(&mut r).map_err(|what| bad(&what))?;
    if r.at < payload.len() {
        dynamics.width = box_width(&mut r, &params.scene).map_err(|what| bad(&what))?;
    }
    if r.at < payload.len() {
        state.time_offset = r.f64().filter(|t| t.is_finite()).ok_or_else(|| bad("time offset"))?;
    }
    let world = if frictional {
        AnyWorld::Frictional(World::from_state(state, dynamics).map_err(|e| bad(&format!("world state: {e}")))?)
    } else {
        AnyWorld::Frictionless(World::from_state(state, dynamics).map_err(|e| bad(&format!("world state: {e}")))?)
    };
    if r.at != payload.len() {
        return Err(bad("trailing bytes after the world state"));
    }
    let scene = params.scene;
    if frictional != (scene.contact.mu > 0.0) {
        return Err(bad("friction flag disagrees with contact.mu"));
    }
    crate::with_world!(&world, w => physical_grains(w.grains(), scene.grains.density)).map_err(|what| bad(&what))?;
    Ok(Layer { scene, seed, rng, world })
}

/// The optional box width record after the world state (written where a preparation changed
/// the width): finite, positive, and at most the scene's width (a preparation only
/// compresses), at least two largest grains plus the skin as the scene's own width must be.
fn box_width(r: &mut Reader, scene: &Scene) -> Result<f64, String> {
    let w = r.f64().ok_or("box width")?;
    let min = 4.0 * scene.grains.r_max + scene.numerics.skin;
    if !(w.is_finite() && w >= min && w <= scene.width()) {
        return Err(format!(
            "box width {w:?} is outside [4 Rmax + skin, the scene's width] = [{min}, {}]",
            scene.width()
        ));
    }
    Ok(w)
}

/// Refuses grains that no run can have made: a non-finite value in any column, a radius
/// that is not positive, or inverse masses and inertias that are neither zero (a fixed
/// grain) nor those of a disk of its radius at areal `density`, `1/m = 1/(density pi r^2)`
/// and `1/I = 2/(m r^2)` (to 1e-9 relative), or a fixed grain with an external load. A
/// negative inverse inertia, say, would make a rotation grow at every step.
fn physical_grains(g: &Grains, density: f64) -> Result<(), String> {
    let columns: [(&str, &[f64]); 10] = [
        ("x", &g.x),
        ("y", &g.y),
        ("vx", &g.vx),
        ("vy", &g.vy),
        ("omega", &g.omega),
        ("ext_fx", &g.ext_fx),
        ("ext_fy", &g.ext_fy),
        ("x_build", &g.x_build),
        ("y_build", &g.y_build),
        ("r", &g.r),
    ];
    for (name, col) in columns {
        if let Some(row) = col.iter().position(|v| !v.is_finite()) {
            return Err(format!("grain {}: {name} = {:?} is not finite", g.tag[row], col[row]));
        }
    }
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    for row in 0..g.len() {
        let r = g.r[row];
        let inv_m = 1.0 / (density * std::f64::consts::PI * r * r);
        let inv_i = 2.0 * inv_m / (r * r);
        let fixed = g.inv_mass[row] == 0.0 && g.inv_inertia[row] == 0.0;
        if r <= 0.0 || !(fixed || near(g.inv_mass[row], inv_m) && near(g.inv_inertia[row], inv_i)) {
            return Err(format!(
                "grain {}: radius {r:?}, inverse mass {:?} and inverse inertia {:?} are not those of a disk of density {density} (or zero for a fixed grain)",
                g.tag[row], g.inv_mass[row], g.inv_inertia[row]
            ));
        }
        // Loads go on mobile grains only: a fixed grain's load would never reach the bottom
        // force, so criterion 3 could never hold (a run to the step budget).
        if fixed && (g.ext_fx[row] != 0.0 || g.ext_fy[row] != 0.0) {
            return Err(format!(
                "grain {}: a fixed grain carries an external load ({:?}, {:?}); loads act on mobile grains only",
                g.tag[row], g.ext_fx[row], g.ext_fy[row]
            ));
        }
        // Fixed grains never move (SPEC section 3): a fixed grain with a velocity or a spin
        // drags the grains on it for ever (a conveyor under the layer), so no run could end.
        if fixed && (g.vx[row] != 0.0 || g.vy[row] != 0.0 || g.omega[row] != 0.0) {
            return Err(format!(
                "grain {}: a fixed grain moves (vx {:?}, vy {:?}, omega {:?}); fixed grains are at rest",
                g.tag[row], g.vx[row], g.vy[row], g.omega[row]
            ));
        }
    }
    Ok(())
}

/// The payload of a container `magic, version, length, CRC-32, payload` after checking its
/// magic bytes, version, length and checksum; `name` is used in error messages.
pub(crate) fn checked_payload<'a>(
    bytes: &'a [u8],
    name: &str,
    magic: &[u8; 16],
    supported: u32,
) -> Result<&'a [u8], CheckpointError> {
    let path = name.to_string();
    if bytes.len() < 16 || &bytes[..16] != magic {
        return Err(CheckpointError::Foreign { path });
    }
    if bytes.len() < HEADER {
        return Err(CheckpointError::Truncated { path, found: bytes.len(), expected: HEADER });
    }
    let version = u32::from_le_bytes(bytes[16..20].try_into().unwrap());
    if version != supported {
        return Err(CheckpointError::Version { path, found: version, supported });
    }
    let len = u64::from_le_bytes(bytes[20..28].try_into().unwrap()) as usize;
    let crc = u32::from_le_bytes(bytes[28..32].try_into().unwrap());
    let expected = HEADER.saturating_add(len);
    if bytes.len() != expected {
        return Err(CheckpointError::Truncated { path, found: bytes.len(), expected });
    }
    let payload = &bytes[HEADER..];
    if crc32fast::hash(payload) != crc {
        return Err(CheckpointError::Corrupted { path });
    }
    Ok(payload)
}

/// A container of `payload`: `magic`, `version`, length, CRC-32, payload.
pub(crate) fn container(magic: &[u8; 16], version: u32, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(magic);
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// True when `bytes` start like a layer checkpoint (its magic bytes).
pub fn is_layer_checkpoint(bytes: &[u8]) -> bool {
    bytes.len() >= 16 && &bytes[..16] == MAGIC
}

/// The world state as [`put_world`] wrote it, or what is wrong with it: every length field
/// is checked ([`Reader::count`]) before the data it announces is read.
fn read_state(r: &mut Reader) -> Result<WorldState, String> {
    let end = || "world state: the bytes end early".to_string();
    let step = r.u64().ok_or_else(end)?;
    let (rebuilds, sorts, rebuilds_since_sort, builds) =
        (r.u64().ok_or_else(end)?, r.u64().ok_or_else(end)?, r.u64().ok_or_else(end)?, r.u64().ok_or_else(end)?);
    let n = r.count(15 * 8, "grain columns (15 of 8 bytes per grain)")?;
    let columns = (0..15)
        .map(|_| (0..n).map(|_| r.f64()).collect::<Option<Vec<f64>>>())
        .collect::<Option<_>>()
        .ok_or_else(end)?;
    let tag = r.u32s("grain tags")?;
    let offsets = r.u32s("neighbour-list offsets")?;
    let partner = r.u32s("neighbour-list partners")?;
    let ns = r.count(2 * 8, "pair states (tangential spring and normal force, 8 bytes each)")?;
    let s = (0..ns).map(|_| r.f64()).collect::<Option<Vec<f64>>>().ok_or_else(end)?;
    let n_sliding = r.count(1, "pair sliding flags")?;
    let sliding = r.take(n_sliding).ok_or_else(end)?.to_vec();
    let f_n = (0..s.len()).map(|_| r.f64()).collect::<Option<Vec<f64>>>().ok_or_else(end)?;
    Ok(WorldState {
        step,
        time_offset: 0.0,
        rebuilds,
        sorts,
        rebuilds_since_sort,
        builds,
        columns,
        tag,
        offsets,
        partner,
        s,
        sliding,
        f_n,
    })
}

pub(crate) fn put_u64(p: &mut Vec<u8>, v: u64) {
    p.extend_from_slice(&v.to_le_bytes());
}
pub(crate) fn put_f64(p: &mut Vec<u8>, v: f64) {
    p.extend_from_slice(&v.to_le_bytes());
}
pub(crate) fn put_bytes(p: &mut Vec<u8>, b: &[u8]) {
    put_u64(p, b.len() as u64);
    p.extend_from_slice(b);
}
fn put_u32s(p: &mut Vec<u8>, v: &[u32]) {
    put_u64(p, v.len() as u64);
    for &x in v {
        p.extend_from_slice(&x.to_le_bytes());
    }
}

/// Reads the little-endian fields that the `put_*` helpers wrote; `None` past the end.
pub(crate) struct Reader<'a> {
    pub(crate) b: &'a [u8],
    pub(crate) at: usize,
}

impl<'a> Reader<'a> {
    pub(crate) fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.at.checked_add(n)?;
        let s = self.b.get(self.at..end)?;
        self.at = end;
        Some(s)
    }
    pub(crate) fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    pub(crate) fn f64(&mut self) -> Option<f64> {
        Some(f64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    pub(crate) fn bytes(&mut self) -> Option<&'a [u8]> {
        let n = usize::try_from(self.u64()?).ok()?;
        self.take(n)
    }
    /// A length field: a count of items of `item_bytes` bytes each (`what` names them),
    /// refused before anything is allocated when the bytes it asks for are above
    /// [`memory_limit`] or beyond the end of the payload.
    pub(crate) fn count(&mut self, item_bytes: u64, what: &str) -> Result<usize, String> {
        let n = self.u64().ok_or_else(|| format!("{what}: the bytes end before the length field"))?;
        let bytes = u128::from(n) * u128::from(item_bytes);
        let limit = memory_limit();
        if bytes > u128::from(limit) {
            return Err(format!(
                "{what}: its length field asks for {n} items, {bytes} bytes, above the memory limit of {limit} bytes (half the machine's memory, or GRANRESP_MAX_MEMORY)"
            ));
        }
        let left = self.b.len() - self.at;
        if bytes > left as u128 {
            return Err(format!(
                "{what}: its length field asks for {n} items, {bytes} bytes, but only {left} bytes are left"
            ));
        }
        Ok(n as usize)
    }
    fn u32s(&mut self, what: &str) -> Result<Vec<u32>, String> {
        let n = self.count(4, what)?;
        let raw = self.take(4 * n).ok_or_else(|| format!("{what}: the bytes end early"))?;
        Ok(raw.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect())
    }
}

/// Whether a checkpoint's scene text sets `equilibrium.settle_time_step_factor` (every scene
/// serialized since session 10 does).
fn names_settle_factor(scene_text: &str) -> bool {
    toml::from_str::<toml::Table>(scene_text).ok().is_some_and(|t| {
        t.get("equilibrium").and_then(|e| e.as_table()).is_some_and(|e| e.contains_key("settle_time_step_factor"))
    })
}
