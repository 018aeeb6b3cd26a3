//! LAMMPS interchange: 2D granular data files (`atom_style sphere`) read and written, and the
//! input script that runs a granresp scene in LAMMPS's GRANULAR package.
//!
//! **Data files** ([`parse_data`], [`data_string`]). The header's `N atoms`, `xlo xhi`,
//! `ylo yhi`, `zlo zhi`; the `Atoms` section (`id type diameter density x y z`, optionally
//! followed by the three image flags) and the optional `Velocities` section
//! (`id vx vy vz wx wy wz`); every other section is skipped. A triclinic box (`xy xz yz`), an
//! `Atoms` section of another style, `z != 0`, a duplicate or missing id, or a number that
//! does not parse is refused with one line naming the file and the line. The density column
//! is not used: LAMMPS versions differ on what it means in 2D (the one Debian ships turns it
//! into `4/3 pi r^3 rho`), so masses come from the scene's areal `grains.density`, and the
//! script sets them with `set density/disc`. A written file has ids `tag + 1`, type 1 for a
//! mobile grain and 2 for a fixed one, the scene's density in the density column, round-trip
//! floats, and a `Velocities` section.
//!
//! **Input script** ([`input_script`]): the scene's contact law, time step, gravity, fixed
//! bottom, periodic x and neighbour skin, as `tools/lammps/` established them against
//! LAMMPS 29 Sep 2021 (see its README): `units lj`, `dimension 2`, `boundary p fm p`,
//! `set group all density/disc rho`, `fix freeze` on the fixed type (which also makes LAMMPS
//! use `m_eff = m_mobile` against the bottom, as granresp does), `fix gravity` and
//! `fix nve/sphere disc` (disk inertia `m r^2/2`) on the mobile type, `fix enforce2d`,
//! `neighbor skin bin` with a rebuild check every step, `comm_modify vel yes`, and the pair
//! style of [`LammpsPair`].

use crate::engine::GrainRecord;
use crate::scene::Scene;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// A refused data file or scene translation: one line naming the file (and line) or key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct LammpsError(pub String);

/// One atom of a data file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DataAtom {
    /// LAMMPS atom id.
    pub id: u64,
    /// Atom type.
    pub kind: u32,
    /// Diameter (length units).
    pub diameter: f64,
    /// Position.
    pub x: f64,
    /// Position y.
    pub y: f64,
    /// Velocity `(vx, vy)` (zero when the file has no `Velocities` section).
    pub v: (f64, f64),
    /// Angular velocity about z.
    pub omega: f64,
}

/// A parsed data file: the box and the atoms in id order.
#[derive(Clone, Debug, PartialEq)]
pub struct DataFile {
    /// `xlo`, `xhi`: the periodic width is `xhi - xlo`.
    pub x_range: (f64, f64),
    /// `ylo`, `yhi`.
    pub y_range: (f64, f64),
    /// Atoms sorted by id.
    pub atoms: Vec<DataAtom>,
}

fn bad(file: &str, line: usize, what: String) -> LammpsError {
    LammpsError(format!("{file}: line {line}: {what}"))
}

/// The numbers of a data line, at least `n` of them.
fn numbers(file: &str, line: usize, text: &str, n: usize, what: &str) -> Result<Vec<f64>, LammpsError> {
    let f: Vec<&str> = text.split_whitespace().collect();
    if f.len() < n {
        return Err(bad(file, line, format!("{} fields, a {what} line has at least {n}", f.len())));
    }
    f.iter()
        .take(n)
        .map(|s| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(file, line, format!("`{s}` is not a finite number ({what})")))
        })
        .collect()
}

/// A whole-number id or type.
fn whole(file: &str, line: usize, v: f64, what: &str) -> Result<u64, LammpsError> {
    if v >= 1.0 && v.fract() == 0.0 && v < 2f64.powi(53) {
        Ok(v as u64)
    } else {
        Err(bad(file, line, format!("{what} {v} is not a positive whole number")))
    }
}

/// Section keywords of data files (the ones this reader does not use are skipped).
const SECTIONS: [&str; 18] = [
    "Atoms",
    "Velocities",
    "Masses",
    "Ellipsoids",
    "Lines",
    "Triangles",
    "Bodies",
    "Bonds",
    "Angles",
    "Dihedrals",
    "Impropers",
    "Pair Coeffs",
    "PairIJ Coeffs",
    "Bond Coeffs",
    "Angle Coeffs",
    "Dihedral Coeffs",
    "Improper Coeffs",
    "BondBond Coeffs",
];

/// Parses the data file `text` (named `file` in errors).
pub fn parse_data(text: &str, file: &str) -> Result<DataFile, LammpsError> {
    let mut n_atoms = None;
    let (mut x_range, mut y_range) = (None, None);
    let mut section: Option<&str> = None;
    let mut atoms: BTreeMap<u64, DataAtom> = BTreeMap::new();
    let mut velocities: BTreeMap<u64, (usize, (f64, f64), f64)> = BTreeMap::new();
    for (k, raw) in text.lines().enumerate().skip(1) {
        let line = k + 1;
        let (body, comment) = match raw.find('#') {
            Some(p) => (raw[..p].trim(), raw[p + 1..].trim()),
            None => (raw.trim(), ""),
        };
        if body.is_empty() {
            continue;
        }
        if let Some(&name) = SECTIONS.iter().find(|&&s| body == s) {
            if name == "Atoms" && !comment.is_empty() && comment != "sphere" {
                return Err(bad(file, line, format!("Atoms # {comment}: atom style {comment}, expected sphere")));
            }
            section = Some(name);
            continue;
        }
        if body.starts_with(|c: char| c.is_ascii_alphabetic()) {
            return Err(bad(file, line, format!("unknown section `{body}`")));
        }
        match section {
            None => {
                let f: Vec<&str> = body.split_whitespace().collect();
                match f.as_slice() {
                    [n, "atoms"] => {
                        n_atoms =
                            Some(n.parse::<usize>().map_err(|_| bad(file, line, format!("`{n}` atoms: not a count")))?)
                    }
                    [lo, hi, "xlo", "xhi"] | [lo, hi, "ylo", "yhi"] => {
                        let v = numbers(file, line, &format!("{lo} {hi}"), 2, "box")?;
                        if v[1] <= v[0] {
                            return Err(bad(file, line, format!("box {lo} {hi}: hi must be above lo")));
                        }
                        if f[2] == "xlo" { x_range = Some((v[0], v[1])) } else { y_range = Some((v[0], v[1])) }
                    }
                    [.., "xy", "xz", "yz"] => {
                        return Err(bad(
                            file,
                            line,
                            "a triclinic box (xy xz yz): granresp's box is rectangular".into(),
                        ));
                    }
                    _ => {} // other header counts and ranges
                }
            }
            Some("Atoms") => {
                let v = numbers(file, line, body, 7, "Atoms (id type diameter density x y z)")?;
                let id = whole(file, line, v[0], "atom id")?;
                let kind = whole(file, line, v[1], "atom type")? as u32;
                if v[2] <= 0.0 {
                    return Err(bad(file, line, format!("atom {id}: diameter {} must be > 0", v[2])));
                }
                if v[6] != 0.0 {
                    return Err(bad(file, line, format!("atom {id}: z = {}, a 2D data file has z = 0", v[6])));
                }
                let atom = DataAtom { id, kind, diameter: v[2], x: v[4], y: v[5], v: (0.0, 0.0), omega: 0.0 };
                if atoms.insert(id, atom).is_some() {
                    return Err(bad(file, line, format!("atom id {id} appears twice")));
                }
            }
            Some("Velocities") => {
                let v = numbers(file, line, body, 7, "Velocities (id vx vy vz wx wy wz)")?;
                let id = whole(file, line, v[0], "atom id")?;
                velocities.insert(id, (line, (v[1], v[2]), v[6]));
            }
            Some(_) => {}
        }
    }
    let n = n_atoms.ok_or_else(|| LammpsError(format!("{file}: no `N atoms` line in the header")))?;
    let x_range = x_range.ok_or_else(|| LammpsError(format!("{file}: no `xlo xhi` line in the header")))?;
    let y_range = y_range.ok_or_else(|| LammpsError(format!("{file}: no `ylo yhi` line in the header")))?;
    if atoms.len() != n {
        return Err(LammpsError(format!("{file}: the header says {n} atoms, the Atoms section has {}", atoms.len())));
    }
    for (id, (line, v, omega)) in velocities {
        let a = atoms
            .get_mut(&id)
            .ok_or_else(|| bad(file, line, format!("velocity of atom {id}, which is not in Atoms")))?;
        (a.v, a.omega) = (v, omega);
    }
    Ok(DataFile { x_range, y_range, atoms: atoms.into_values().collect() })
}

impl DataFile {
    /// The grains of the file: the atoms whose type is in `fixed_types` are fixed, the others
    /// mobile; tags `0..` go to the mobile atoms in id order, then to the fixed ones (granresp's
    /// convention, which the response's overload points rely on); x is shifted by `-xlo` and
    /// wrapped into `[0, W)`, y kept; fixed grains get zero velocities.
    pub fn records(&self, fixed_types: &[u32]) -> Vec<GrainRecord> {
        let width = self.x_range.1 - self.x_range.0;
        let is_fixed = |a: &DataAtom| fixed_types.contains(&a.kind);
        let ordered = self.atoms.iter().filter(|a| !is_fixed(a)).chain(self.atoms.iter().filter(|a| is_fixed(a)));
        ordered
            .enumerate()
            .map(|(tag, a)| {
                let fixed = is_fixed(a);
                let (vx, vy, omega) = if fixed { (0.0, 0.0, 0.0) } else { (a.v.0, a.v.1, a.omega) };
                let x = (a.x - self.x_range.0).rem_euclid(width);
                GrainRecord { tag: tag as u32, x, y: a.y, r: 0.5 * a.diameter, vx, vy, omega, fixed }
            })
            .collect()
    }
}

/// The data file of `grains` (in tag order) in a periodic box of width `width`, with `density`
/// in the density column (see the module doc).
pub fn data_string(grains: &[GrainRecord], width: f64, density: f64, title: &str) -> String {
    let lo = grains.iter().map(|g| g.y - g.r).fold(f64::INFINITY, f64::min);
    let hi = grains.iter().map(|g| g.y + g.r).fold(f64::NEG_INFINITY, f64::max);
    let (ylo, yhi) = if grains.is_empty() { (-1.0, 1.0) } else { (lo - 1.0, hi + 1.0) };
    let mut s = String::with_capacity(120 * (2 * grains.len() + 10));
    let _ = writeln!(s, "{title}\n\n{} atoms\n2 atom types\n", grains.len());
    let _ = writeln!(s, "0.0 {width:?} xlo xhi\n{ylo:?} {yhi:?} ylo yhi\n-0.5 0.5 zlo zhi\n");
    s.push_str("Atoms # sphere\n\n");
    for g in grains {
        let kind = if g.fixed { 2 } else { 1 };
        let _ = writeln!(s, "{} {kind} {:?} {density:?} {:?} {:?} 0.0", g.tag as u64 + 1, 2.0 * g.r, g.x, g.y);
    }
    s.push_str("\nVelocities\n\n");
    for g in grains {
        let (vx, vy, w) = if g.fixed { (0.0, 0.0, 0.0) } else { (g.vx, g.vy, g.omega) };
        let _ = writeln!(s, "{} {vx:?} {vy:?} 0.0 0.0 0.0 {w:?}", g.tag as u64 + 1);
    }
    s
}

/// The LAMMPS pair style of an export.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LammpsPair {
    /// `gran/hooke/history`: the style a LAMMPS user reaches for, and the fastest. Its normal
    /// dashpot is `m_eff gamman v_n` with one `gamman` for all pairs; granresp's per-pair
    /// `2 zeta sqrt(m_eff kn)` is matched for two grains of the mean mass,
    /// `gamman = 2 zeta sqrt(kn / m_ref)`, `m_ref = <m>/2`, so a pair's damping ratio is
    /// `zeta sqrt(m_eff / m_ref)` instead of `zeta`.
    Hooke,
    /// `granular` with `hooke` and `damping tsuji`: `eta_n = alpha(e) sqrt(m_eff kn)`, with the
    /// `e` that makes `alpha(e) = 2 zeta`, granresp's per-pair damping exactly; possible for
    /// `zeta <= 0.636` only.
    Granular,
}

/// LAMMPS's `damping tsuji` fit, `alpha(e)` (`pair_granular.cpp`).
pub fn tsuji_alpha(e: f64) -> f64 {
    1.2728 - 4.2783 * e + 11.087 * e * e - 22.348 * e.powi(3) + 27.467 * e.powi(4) - 18.022 * e.powi(5)
        + 4.8218 * e.powi(6)
}

/// The `e` in `[0, 1]` with `tsuji_alpha(e) = alpha` (bisection to the last bit; `alpha(e)`
/// falls from 1.2728 at 0 to 0 at 1), None when `alpha` is outside `[alpha(1), alpha(0)]`.
pub fn tsuji_e_for(alpha: f64) -> Option<f64> {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    if !(tsuji_alpha(hi)..=tsuji_alpha(lo)).contains(&alpha) {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid == lo || mid == hi {
            break;
        }
        if tsuji_alpha(mid) > alpha { lo = mid } else { hi = mid }
    }
    Some(0.5 * (lo + hi))
}

/// The `pair_style` and `pair_coeff` lines of `scene`'s contact law in `pair`.
pub fn pair_commands(scene: &Scene, pair: LammpsPair) -> Result<[String; 2], LammpsError> {
    let c = &scene.contact;
    if c.gt != 0.0 {
        return Err(LammpsError(format!(
            "contact.gt = {}: a tangential dashpot is not translated (LAMMPS scales it by m_eff); export a scene with gt = 0",
            c.gt
        )));
    }
    let clip = if c.limit_damping { " limit_damping" } else { "" };
    Ok(match pair {
        LammpsPair::Hooke => {
            let m_ref = scene.mean_mass() / 2.0;
            let gamman = 2.0 * c.zeta * (c.kn / m_ref).sqrt();
            [
                format!("pair_style gran/hooke/history {:?} {:?} {gamman:?} 0.0 {:?} 0{clip}", c.kn, c.kt, c.mu),
                "pair_coeff * *".into(),
            ]
        }
        LammpsPair::Granular => {
            let e = tsuji_e_for(2.0 * c.zeta).ok_or_else(|| {
                LammpsError(format!(
                    "--pair granular: contact.zeta = {} is above 0.636, the largest damping LAMMPS's tsuji form reaches; use --pair hooke",
                    c.zeta
                ))
            })?;
            [
                "pair_style granular".into(),
                format!(
                    "pair_coeff * * hooke {:?} {e:?} tangential linear_history {:?} 0.0 {:?} damping tsuji{clip}",
                    c.kn, c.kt, c.mu
                ),
            ]
        }
    })
}

/// `in.granresp`: runs `data.lmp` in LAMMPS with `scene`'s physics and time step `dt` (see
/// the module doc). Index variables that `lmp -var NAME VALUE` overrides: `steps` (1000),
/// `thermo_every` (100), `rest_tol` (0: off; else a `fix halt` when the kinetic energy per
/// mobile grain, translation + disk rotation, falls below it) and `final` (`final.lmp`, the
/// data file written at the end). The thermo columns are `step c_ke c_erot c_pe`: translational
/// and rotational (`I = m r^2/2`) kinetic energy and the potential energy `sum m g y` of the
/// mobile grains, totals with 17 digits.
pub fn input_script(scene: &Scene, dt: f64, pair: LammpsPair) -> Result<String, LammpsError> {
    let [style, coeff] = pair_commands(scene, pair)?;
    let g = scene.gravity.g;
    let lines = [
        "# granresp export: the scene of data.lmp in LAMMPS (GRANULAR package).".to_string(),
        "# lmp -in in.granresp [-var steps N] [-var thermo_every N] [-var rest_tol KE] [-var final FILE]".into(),
        "variable steps index 1000".into(),
        "variable thermo_every index 100".into(),
        "variable rest_tol index 0".into(),
        "variable final index final.lmp".into(),
        "units lj".into(),
        "dimension 2".into(),
        "atom_style sphere".into(),
        "boundary p fm p".into(),
        "comm_modify vel yes".into(),
        "processors * 1 1".into(),
        "read_data data.lmp".into(),
        "# read_data's density column gives 4/3 pi r^3 rho even in 2D; disks have m = rho pi r^2".into(),
        format!("set group all density/disc {:?}", scene.grains.density),
        "group mobile type 1".into(),
        "group bottom type 2".into(),
        format!("timestep {dt:?}"),
        format!("neighbor {:?} bin", scene.numerics.skin),
        "neigh_modify delay 0 every 1 check yes".into(),
        style,
        coeff,
        "fix frz bottom freeze".into(),
        format!("fix grav mobile gravity {g:?} vector 0 -1 0"),
        "fix int mobile nve/sphere disc".into(),
        "fix e2d all enforce2d".into(),
        "compute ke all ke".into(),
        "compute om all property/atom omegaz radius mass".into(),
        "# disk rotational energy I w^2/2, I = m r^2/2 (compute erotate/sphere assumes 2/5)".into(),
        "variable erot atom 0.25*c_om[3]*c_om[2]*c_om[2]*c_om[1]*c_om[1]".into(),
        "compute erot all reduce sum v_erot".into(),
        format!("variable pe atom {g:?}*mass*y"),
        "compute pe mobile reduce sum v_pe".into(),
        "variable nmob equal count(mobile)".into(),
        "variable kpg equal (c_ke+c_erot)/v_nmob".into(),
        "thermo_style custom step c_ke c_erot c_pe".into(),
        "thermo_modify norm no lost error flush yes format float %.17g".into(),
        "thermo ${thermo_every}".into(),
        "if \"${rest_tol} > 0\" then \"fix stop all halt ${thermo_every} v_kpg < ${rest_tol} error continue\"".into(),
        "run ${steps}".into(),
        "write_data ${final} nocoeff".into(),
    ];
    Ok(lines.join("\n") + "\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tsuji_inverse_reproduces_the_damping_asked_for() {
        // compare.py's value at zeta = 0.5 (tools/lammps/README.md): e = 0.0769387.
        let e = tsuji_e_for(1.0).unwrap();
        assert!((e - 0.0769387).abs() < 1e-7, "{e}");
        assert!((tsuji_alpha(e) - 1.0).abs() < 1e-14);
        assert_eq!(tsuji_e_for(2.0), None);
    }

    #[test]
    fn refusals_name_the_line_or_key() {
        let head = "t\n\n1 atoms\n0 4 xlo xhi\n-1 3 ylo yhi\n-0.5 0.5 zlo zhi\n\n";
        let e = parse_data(&format!("{head}Atoms # atomic\n\n1 1 0 0 0\n"), "d.lmp").unwrap_err().0;
        assert_eq!(e, "d.lmp: line 8: Atoms # atomic: atom style atomic, expected sphere");
        let e = parse_data(&format!("{head}Atoms\n\n1 1 0.5 1 1.0 1.0 0.25\n"), "d.lmp").unwrap_err().0;
        assert_eq!(e, "d.lmp: line 10: atom 1: z = 0.25, a 2D data file has z = 0");
        let e = parse_data(&format!("{head}Atoms\n\n1 1 0.5 1 x 1.0 0\n"), "d.lmp").unwrap_err().0;
        assert!(e.starts_with("d.lmp: line 10: `x` is not a finite number"), "{e}");
        let e = parse_data(&format!("{head}Atoms\n\n1 1 0.5 1 1 1 0\n2 1 0.5 1 2 1 0\n"), "d.lmp").unwrap_err().0;
        assert_eq!(e, "d.lmp: the header says 1 atoms, the Atoms section has 2");
        let mut s = Scene::default();
        s.contact.gt = 1.0;
        assert!(pair_commands(&s, LammpsPair::Hooke).unwrap_err().0.starts_with("contact.gt = 1"));
        let s = Scene::default();
        assert!(
            pair_commands(&s, LammpsPair::Granular).unwrap_err().0.starts_with("--pair granular: contact.zeta = 1")
        );
    }

    #[test]
    fn image_flags_and_lo_shift_wrap_into_the_box() {
        let text = "t\n\n2 atoms\n2 atom types\n-1 3 xlo xhi\n-1 3 ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n\
                    5 2 1.0 1 -0.5 0.0 0.0 0 0 0\n3 1 0.5 1 2.5 1.0 0.0 1 0 0\n\nVelocities\n\n3 0.1 0.2 0 0 0 7\n";
        let d = parse_data(text, "t").unwrap();
        let r = d.records(&[2]);
        // The mobile atom (id 3) gets tag 0, the fixed one (id 5) tag 1.
        assert_eq!((r[0].tag, r[0].fixed, r[0].x, r[0].vx, r[0].omega), (0, false, 3.5, 0.1, 7.0));
        assert_eq!((r[1].tag, r[1].fixed, r[1].x, r[1].r), (1, true, 0.5, 0.5));
    }
}
