//! The stiffness matrix of a static layer's contact network and its exact linear response
//! to unit point loads: assemble once, factor once (sparse Cholesky), solve
//! every right-hand side in one call, and turn the displacements into contact-force increments.
//!
//! # Degrees of freedom
//! Every kept mobile grain has `(u_x, u_y)` (length units) and, when at least one of its kept
//! contacts has a tangential spring, `theta` (radians, counter-clockwise positive). Fixed
//! (bottom) grains are clamped and have no dofs. Dofs are numbered in tag order
//! (`u_x, u_y[, theta]` per grain), so the numbering does not depend on the storage order.
//! x is periodic: the contact normals of [`crate::engine::World::contacts`] are built from the
//! minimum-image branch vector, which is all the assembly needs (no coordinate is unwrapped).
//!
//! # One contact `i-j`
//! Sign conventions of [`crate::engine::contact::law`]: `n` unit normal from `j` to `i`, `t = (-n_y, n_x)`,
//! force on `i` = `f_n n + f_t t` (opposite on `j`), torque on each grain `-r f_t`, branch
//! length `d = |x_i - x_j| = r_i + r_j - delta`. With `du = u_i - u_j`, the contact's three
//! relative displacements (linear in the dofs, length units) are
//! - opening `a_n = b_n . u = n . du` (the overlap changes by `-a_n`),
//! - tangential slip of the contact point `a_t = b_t . u = t . du - (r_i theta_i + r_j theta_j)`,
//!   exactly the engine's `v_t dt` (`v_t = (v_i - v_j) . t - (r_i w_i + r_j w_j)`), so the
//!   elastic tangential displacement changes by `ds = a_t`,
//! - transverse relative translation `a_g = b_g . u = t . du`, which turns the branch vector
//!   by the angle `a_g / d` (`dn = (a_g/d) t`, `dt = -(a_g/d) n`).
//!
//! The increments (forces in force units) are
//! - `df_n = -kn a_n` (compression positive), `df_t = -kt a_t` (the engine's `f_t = -kt s`);
//! - force vector on `i`: `dF_i = df_n n + df_t t + f_n dn + f_t dt`
//!   `= df_n n + df_t t + (f_n/d) a_g t - (f_t/d) a_g n`: the existing forces turn with the
//!   branch vector (the torque `-r f_t` does not: it only sees `df_t`).
//!
//! `K = -d(contact forces)/du` is the sum over contacts of
//! `kn b_n b_n^T + kt b_t b_t^T - (f_n/d) b_g b_g^T + (f_t/d) b_n b_g^T`.
//! The third term is the geometric stiffness of the normal pre-stress, `-(f_n/d)(I - n n^T)`
//! on the relative translation (the Hessian of a central potential `V(d)` with `V' = -f_n`);
//! it is symmetric and included by default ([`Options::normal_prestress`]). The fourth,
//! the rotation of the existing tangential force, is **not symmetric** (the tangential spring
//! with its history is not conservative); it is of the same order as the third
//! (`|f_t| <= mu f_n`); both are `O(f_n / (kn d))` relative to the springs (`~1e-3..1e-2` in the
//! paper's layers) but act on the soft modes of the network, so their effect on the response
//! is larger than that. Measured on a paper-100 layer (tests/stiffness.rs): the normal term
//! changes the contact-force response by 3e-2 (relative L2) and is needed to agree with MD;
//! the tangential term changes it by 4e-4, below the MD's equilibrium tolerance (it brings a
//! tightly relaxed MD response from ~3e-4..8e-4 to ~2e-4..8e-4). It is therefore left out by
//! default so that `K` is symmetric positive definite and factors with Cholesky;
//! [`Options::tangential_prestress`] adds it and switches to sparse LU.
//! The force increments returned always use exactly the terms that are in `K`, so the
//! linear response is an exact equilibrium of the operator that was solved.
//!
//! # Range of validity
//! The linear response is the exact small-load response of the reference network. It stops
//! being so at the first load where a contact opens, a contact reaches the Coulomb limit, or a
//! gap of the neighbour list closes; [`LinearNetwork::first_failure`] computes that load for
//! each unit response. On paper-100 it is 0.4 to 1.8 mean weights, and the MD overload agrees
//! with the linear response to the MD's equilibrium tolerance (1e-3..4e-3, relative L2 of the
//! contact force vectors) below it and differs by O(1) (0.2..0.7 at `F0 = 5`) beyond it.
//!
//! # Sliding contacts
//! A contact at the Coulomb limit in the reference contributes its normal spring and the
//! geometric term only (`kt` taken as 0, `df_t = 0`): its tangential force stays `f_t` (= `mu
//! f_n` in magnitude; it turns with the contact when [`Options::tangential_prestress`] is on).
//! The alternative, `df_t = sign(f_t) mu df_n`
//! (continued sliding), is non-symmetric and valid only if the slip keeps its direction, which
//! is unknown before solving (a reversing slip sticks and is elastic). Deposited reference
//! layers have no sliding contact (equilibrium criterion 2), so the choice only matters for
//! states that are not at equilibrium; [`LinearNetwork::sliding_contacts`] counts them.
//!
//! # Singular grains
//! Grains that would make `K` singular are removed and reported in [`LinearNetwork::excluded`]:
//! rattlers (no contact) and grains with one contact (a single contact cannot hold a grain:
//! rolling about it is a zero, or with the geometric term negative, stiffness mode), pruned
//! repeatedly (a grain whose second contact was with an excluded grain goes too). The contacts
//! of an excluded grain carry no increment: such a grain is a dead load in the linear
//! response. The rotation of a kept grain whose contacts all lack a tangential spring (all
//! sliding, or a frictionless scene) is removed ([`LinearNetwork::free_rotations`]); nothing
//! depends on it. A singularity that survives (e.g. a grain held only by parallel contacts)
//! makes the Cholesky factorization fail with [`StiffnessError::NotPositiveDefinite`] naming the
//! grain and dof of the pivot, never a panic.

use crate::engine::Tag;
use crate::engine::World;
use crate::engine::{Contact, Friction};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::linalg::solvers::Lu;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Mat, Side};
use std::time::Instant;

/// Marker of a missing (clamped or removed) dof.
const NONE: u32 = u32::MAX;

/// A degree of freedom of a grain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Dof {
    /// Horizontal displacement (length).
    Ux,
    /// Vertical displacement, up (length).
    Uy,
    /// Rotation, counter-clockwise (radians).
    Theta,
}

impl Dof {
    /// Name in reports: `u_x`, `u_y`, `theta`.
    pub fn name(self) -> &'static str {
        match self {
            Dof::Ux => "u_x",
            Dof::Uy => "u_y",
            Dof::Theta => "theta",
        }
    }
}

/// Which terms enter `K`, and how it is factored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Geometric stiffness of the normal pre-stress, `-(f_n/d) b_g b_g^T` (symmetric).
    /// Default true.
    pub normal_prestress: bool,
    /// Rotation of the existing tangential force, `+(f_t/d) b_n b_g^T` (non-symmetric: `K` is
    /// then factored with sparse LU instead of Cholesky). Default false.
    pub tangential_prestress: bool,
    /// Cholesky variant: `None` lets faer choose, `Some(true)` forces the supernodal and
    /// `Some(false)` the simplicial factorization (a tuning and testing knob).
    pub supernodal: Option<bool>,
    /// Sliding contacts keep their tangential spring `kt` (the elastic tangent of the return
    /// mapping, exact for a contact that unloads into the cone; the static solve's
    /// initial-stiffness iterations, [`crate::protocol::statics`]) instead of `kt = 0`.
    /// Default false.
    pub sliding_springs: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options { normal_prestress: true, tangential_prestress: false, supernodal: None, sliding_springs: false }
    }
}

/// A mobile grain removed from the linear system.
#[derive(Clone, Debug, PartialEq)]
pub struct Excluded {
    /// The grain's permanent tag.
    pub tag: Tag,
    /// Its number of contacts in the layer (all contacts of `w.contacts()`).
    pub contacts: usize,
    /// Why it was removed.
    pub reason: &'static str,
}

/// Why [`Excluded::reason`]: no contact at all.
pub const RATTLER: &str = "rattler: no contact";
/// Why [`Excluded::reason`]: a single contact cannot hold the grain.
pub const ONE_CONTACT: &str = "one contact: a single contact leaves a zero (rolling) stiffness mode";
/// Why [`Excluded::reason`]: fewer than two contacts once excluded neighbours are removed.
pub const PRUNED: &str = "fewer than two contacts once the excluded grains are removed";

/// The increment of one contact's force per unit load: forces per unit force, i.e.
/// dimensionless (multiply by the load `F0` for force units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Increment {
    /// `df_n = -kn a_n`, compression positive, along the reference normal.
    pub dfn: f64,
    /// `df_t = -kt a_t`, along the reference `t` on grain `i` (0 for a sliding contact).
    pub dft: f64,
    /// Force-vector increment on grain `i`, x: `df_n n_x + df_t t_x` + the turning of the
    /// existing force (see the module documentation).
    pub dfx: f64,
    /// Force-vector increment on grain `i`, y.
    pub dfy: f64,
}

/// The first contact to leave the linear regime when a unit response is scaled up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Failure {
    /// The load (force units, the multiple of the unit load) at which it happens.
    pub load: f64,
    /// Index of the contact in [`LinearNetwork::contacts`] (of the gap in
    /// [`LinearNetwork::gaps`] for [`FailureKind::Closes`]).
    pub contact: usize,
    /// What happens there.
    pub kind: FailureKind,
}

/// How a contact leaves the linear regime.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailureKind {
    /// `f_n + F df_n` reaches 0: the contact opens.
    Opens,
    /// `|f_t + F df_t|` reaches `mu (f_n + F df_n)`: the contact starts sliding.
    Slides,
    /// A gap of the neighbour list (a pair within the Verlet skin, not touching) closes:
    /// a new contact forms. [`Failure::contact`] then indexes [`LinearNetwork::gaps`].
    Closes,
}

/// Why the linear network could not be built or solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StiffnessError {
    /// Cholesky met a non-positive pivot: `K` has a zero or negative stiffness mode; `pivot`
    /// is the index of the dof (in the dof numbering) owned by grain `tag`.
    #[error(
        "the stiffness matrix is not positive definite: Cholesky pivot {pivot} ({dof} of grain {tag}) is not positive \
         (a zero or unstable mode: e.g. a grain held only by parallel contacts, or a geometric softening larger than the springs)"
    )]
    NotPositiveDefinite {
        /// Tag of the grain owning the pivot's dof.
        tag: Tag,
        /// Which of its dofs: `u_x`, `u_y` or `theta`.
        dof: &'static str,
        /// Index of the dof in the dof numbering.
        pivot: usize,
    },
    /// A load on a grain that has no `u_y` in the system (fixed, excluded, or unknown tag).
    #[error("grain {tag} has no degree of freedom in the linear network: {reason}")]
    NotInSystem {
        /// Tag of the loaded grain.
        tag: Tag,
        /// Why it has no `u_y`: fixed, excluded (and why), or no such tag.
        reason: String,
    },
    /// The solution of one right-hand side is not finite or does not satisfy `K u = f`
    /// to 1e-8 relative (`tag`: the grain carrying that column's largest load).
    #[error(
        "the linear solve failed for the load on grain {tag}: relative residual |K u - f|/|f| = {residual:e} (singular matrix?)"
    )]
    BadSolve {
        /// Tag of the grain carrying the column's largest load.
        tag: Tag,
        /// Relative residual `|K u - f| / |f|` of that column.
        residual: f64,
    },
    /// Every mobile grain was excluded.
    #[error("no mobile grain keeps a degree of freedom (every grain excluded)")]
    Empty,
    /// An error of faer itself (allocation, index overflow), with its message.
    #[error("sparse linear algebra (faer): {0}")]
    Faer(String),
}

/// The linear operator of one contact, in the dof numbering.
#[derive(Clone, Copy, Debug)]
struct Spring {
    /// `u_x, u_y, theta` of `i`, then of `j` (`NONE`: clamped or removed).
    dofs: [u32; 6],
    bn: [f64; 6],
    bt: [f64; 6],
    bg: [f64; 6],
    kn: f64,
    /// 0 for a sliding or frictionless contact.
    kt: f64,
    /// `f_n / d` (0 without the normal pre-stress term).
    gn: f64,
    /// `f_t / d` (0 without the tangential pre-stress term).
    gt: f64,
    nx: f64,
    ny: f64,
    /// False for a contact of an excluded grain or between two fixed grains.
    active: bool,
}

impl Spring {
    /// `(a_n, a_t, a_g)` of one displacement column.
    #[inline]
    fn relative(&self, u: faer::ColRef<'_, f64>) -> (f64, f64, f64) {
        let (mut an, mut at, mut ag) = (0.0, 0.0, 0.0);
        for a in 0..6 {
            if self.dofs[a] != NONE {
                let x = u[self.dofs[a] as usize];
                an += self.bn[a] * x;
                at += self.bt[a] * x;
                ag += self.bg[a] * x;
            }
        }
        (an, at, ag)
    }

    fn increment(&self, u: faer::ColRef<'_, f64>) -> Increment {
        if !self.active {
            return Increment::default();
        }
        let (an, at, ag) = self.relative(u);
        let (tx, ty) = (-self.ny, self.nx);
        let dfn = -self.kn * an;
        let dft = -self.kt * at;
        // Along n: df_n - (f_t/d) a_g; along t: df_t + (f_n/d) a_g.
        let along_n = dfn - self.gt * ag;
        let along_t = dft + self.gn * ag;
        Increment { dfn, dft, dfx: along_n * self.nx + along_t * tx, dfy: along_n * self.ny + along_t * ty }
    }
}

/// A pair of the neighbour list that does not touch in the reference, `gap = d - r_i - r_j > 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gap {
    /// Tags of the two grains.
    pub tags: (Tag, Tag),
    /// Surface separation (length).
    pub gap: f64,
    /// `u_x, u_y` of `i`, then of `j` (`NONE`: clamped or removed).
    dofs: [u32; 4],
    nx: f64,
    ny: f64,
}

/// The Cholesky factor (symbolic structure + values) or the LU factor.
enum Factor {
    Llt { symbolic: SymbolicCholesky<usize>, values: Vec<f64> },
    Lu(Lu<usize, f64>),
}

impl std::fmt::Debug for Factor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Factor::Llt { values, .. } => write!(f, "Llt {{ nnz: {} }}", values.len()),
            Factor::Lu(_) => write!(f, "Lu"),
        }
    }
}

/// The assembled, factored stiffness matrix of a static layer's contact network.
#[derive(Debug)]
pub struct LinearNetwork {
    contacts: Vec<Contact>,
    springs: Vec<Spring>,
    /// Tags of the two grains of each contact.
    contact_tags: Vec<(Tag, Tag)>,
    /// `dof_of[tag] = [u_x, u_y, theta]` (`NONE` when absent).
    dof_of: Vec<[u32; 3]>,
    /// Owner of each dof.
    owner: Vec<(Tag, Dof)>,
    /// Why a mobile grain is not in the system, by tag (None: kept or fixed).
    why_not: Vec<Option<&'static str>>,
    fixed: Vec<bool>,
    excluded: Vec<Excluded>,
    free_rotations: Vec<Tag>,
    sliding: usize,
    mu: f64,
    gaps: Vec<Gap>,
    k: SparseColMat<usize, f64>,
    factor: Factor,
    options: Options,
    assembly_s: f64,
    factor_s: f64,
}

impl LinearNetwork {
    /// Assembles and factors `K` of the current state of `w` with the default [`Options`]
    /// (normal pre-stress included, tangential pre-stress not, Cholesky).
    pub fn assemble<F: Friction>(w: &World<F>) -> Result<LinearNetwork, StiffnessError> {
        LinearNetwork::assemble_with(w, Options::default())
    }

    /// Assembles and factors `K` of the current state of `w` (its contacts, pre-stress and
    /// sliding flags as [`World::contacts`] reports them) with the chosen terms.
    pub fn assemble_with<F: Friction>(w: &World<F>, options: Options) -> Result<LinearNetwork, StiffnessError> {
        let t0 = Instant::now();
        let g = w.grains();
        let law = &w.dynamics().law;
        let n = g.len();
        let contacts = w.contacts();
        let friction = F::ON && law.kt > 0.0;

        // Contacts per row, and the pruning of grains with fewer than two.
        let mut all = vec![0usize; n];
        let mut nbrs: Vec<Vec<usize>> = vec![Vec::new(); n];
        for c in &contacts {
            all[c.i] += 1;
            all[c.j] += 1;
            nbrs[c.i].push(c.j);
            nbrs[c.j].push(c.i);
        }
        let mobile = |row: usize| !g.is_fixed(row);
        let mut kept: Vec<bool> = (0..n).map(mobile).collect();
        let mut live = all.clone();
        let mut why_not: Vec<Option<&'static str>> = vec![None; n];
        let mut stack: Vec<usize> = (0..n).filter(|&r| kept[r] && live[r] < 2).collect();
        while let Some(r) = stack.pop() {
            if !kept[r] {
                continue;
            }
            kept[r] = false;
            why_not[g.tag[r] as usize] = Some(match all[r] {
                0 => RATTLER,
                1 => ONE_CONTACT,
                _ => PRUNED,
            });
            for &p in &nbrs[r] {
                if kept[p] {
                    live[p] -= 1;
                    if live[p] < 2 {
                        stack.push(p);
                    }
                }
            }
        }
        let mut excluded: Vec<Excluded> = (0..n)
            .filter(|&r| mobile(r) && !kept[r])
            .map(|r| Excluded { tag: g.tag[r], contacts: all[r], reason: why_not[g.tag[r] as usize].unwrap() })
            .collect();
        excluded.sort_by_key(|e| e.tag);

        // A contact is active when neither grain is excluded and not both are fixed.
        let in_net = |row: usize| kept[row] || g.is_fixed(row);
        let active: Vec<bool> =
            contacts.iter().map(|c| in_net(c.i) && in_net(c.j) && (kept[c.i] || kept[c.j])).collect();
        let sticks = |c: &Contact| friction && (options.sliding_springs || !c.force.sliding);
        let mut has_spring = vec![false; n];
        let mut sliding = 0;
        for (c, &a) in contacts.iter().zip(&active) {
            sliding += c.force.sliding as usize;
            if a && sticks(c) {
                has_spring[c.i] = true;
                has_spring[c.j] = true;
            }
        }

        // Dofs in tag order.
        let mut dof_of = vec![[NONE; 3]; n];
        let mut owner = Vec::new();
        let mut free_rotations = Vec::new();
        for tag in 0..n as Tag {
            let row = g.row_of[tag as usize] as usize;
            if !kept[row] {
                continue;
            }
            let d = &mut dof_of[tag as usize];
            d[0] = owner.len() as u32;
            owner.push((tag, Dof::Ux));
            d[1] = owner.len() as u32;
            owner.push((tag, Dof::Uy));
            if has_spring[row] {
                d[2] = owner.len() as u32;
                owner.push((tag, Dof::Theta));
            } else {
                free_rotations.push(tag);
            }
        }
        let ndof = owner.len();
        if ndof == 0 {
            return Err(StiffnessError::Empty);
        }

        // Springs and triplets.
        let mut springs = Vec::with_capacity(contacts.len());
        let mut triplets: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(36 * contacts.len());
        for (c, &act) in contacts.iter().zip(&active) {
            let f = &c.force;
            let (nx, ny) = (f.nx, f.ny);
            let (tx, ty) = (-ny, nx);
            let (ri, rj) = (g.r[c.i], g.r[c.j]);
            let d = ri + rj - f.delta;
            let (di, dj) = (dof_of[g.tag[c.i] as usize], dof_of[g.tag[c.j] as usize]);
            let s = Spring {
                dofs: [di[0], di[1], di[2], dj[0], dj[1], dj[2]],
                bn: [nx, ny, 0.0, -nx, -ny, 0.0],
                bt: [tx, ty, -ri, -tx, -ty, -rj],
                bg: [tx, ty, 0.0, -tx, -ty, 0.0],
                kn: law.kn,
                kt: if sticks(c) { law.kt } else { 0.0 },
                gn: if options.normal_prestress { f.f_n / d } else { 0.0 },
                gt: if options.tangential_prestress && friction { f.ft / d } else { 0.0 },
                nx,
                ny,
                active: act,
            };
            if act {
                for a in 0..6 {
                    if s.dofs[a] == NONE {
                        continue;
                    }
                    for b in 0..6 {
                        if s.dofs[b] == NONE {
                            continue;
                        }
                        // Products of the b-vector entries first: exactly symmetric in (a, b).
                        let v = s.kn * (s.bn[a] * s.bn[b]) + s.kt * (s.bt[a] * s.bt[b]) - s.gn * (s.bg[a] * s.bg[b])
                            + s.gt * s.bn[a] * s.bg[b];
                        if v != 0.0 {
                            triplets.push(Triplet::new(s.dofs[a] as usize, s.dofs[b] as usize, v));
                        }
                    }
                }
            }
            springs.push(s);
        }
        let k = SparseColMat::<usize, f64>::try_new_from_triplets(ndof, ndof, &triplets)
            .map_err(|e| StiffnessError::Faer(format!("assembly: {e:?}")))?;
        let assembly_s = t0.elapsed().as_secs_f64();

        let t1 = Instant::now();
        let factor = if options.tangential_prestress && friction {
            Factor::Lu(k.sp_lu().map_err(|e| StiffnessError::Faer(format!("sparse LU: {e:?}")))?)
        } else {
            cholesky(&k, options.supernodal, &owner)?
        };
        let factor_s = t1.elapsed().as_secs_f64();

        // Pairs of the neighbour list that do not touch (they may close under load).
        let mut gaps = Vec::new();
        for (i, j) in w.near_pairs() {
            let (dx, dy) = (crate::engine::wrap_delta(g.x[i] - g.x[j], w.width()), g.y[i] - g.y[j]);
            let dist = dx.hypot(dy);
            let gap = dist - g.r[i] - g.r[j];
            if gap > 0.0 && (kept[i] || kept[j]) && in_net(i) && in_net(j) {
                let (di, dj) = (dof_of[g.tag[i] as usize], dof_of[g.tag[j] as usize]);
                gaps.push(Gap {
                    tags: (g.tag[i], g.tag[j]),
                    gap,
                    dofs: [di[0], di[1], dj[0], dj[1]],
                    nx: dx / dist,
                    ny: dy / dist,
                });
            }
        }
        let contact_tags = contacts.iter().map(|c| (g.tag[c.i], g.tag[c.j])).collect();
        let fixed = (0..n as Tag).map(|t| g.is_fixed(g.row_of[t as usize] as usize)).collect();
        Ok(LinearNetwork {
            contacts,
            springs,
            contact_tags,
            dof_of,
            owner,
            why_not,
            fixed,
            excluded,
            free_rotations,
            sliding,
            mu: if friction { law.mu } else { 0.0 },
            gaps,
            k,
            factor,
            options,
            assembly_s,
            factor_s,
        })
    }

    /// The mobile grains removed from the system (rattlers, one contact, pruned), by tag.
    pub fn excluded(&self) -> &[Excluded] {
        &self.excluded
    }

    /// Tags of the kept grains whose rotation dof was removed (no tangential spring among
    /// their contacts: all sliding, or a frictionless scene).
    pub fn free_rotations(&self) -> &[Tag] {
        &self.free_rotations
    }

    /// Contacts at the Coulomb limit in the reference (assembled without tangential spring).
    pub fn sliding_contacts(&self) -> usize {
        self.sliding
    }

    /// Contacts that carry an increment (not touching an excluded grain, not fixed-fixed).
    pub fn active_contacts(&self) -> usize {
        self.springs.iter().filter(|s| s.active).count()
    }

    /// The terms and factorization used.
    pub fn options(&self) -> Options {
        self.options
    }

    /// Number of unknowns (dofs).
    pub fn dofs(&self) -> usize {
        self.owner.len()
    }

    /// Stored entries of `K` (both triangles).
    pub fn nnz(&self) -> usize {
        self.k.compute_nnz()
    }

    /// Stored values of the Cholesky factor `L` (0 for the LU path, whose size faer does not expose).
    pub fn factor_nnz(&self) -> usize {
        match &self.factor {
            Factor::Llt { values, .. } => values.len(),
            Factor::Lu(_) => 0,
        }
    }

    /// Memory of the Cholesky factor in bytes: 8 per value plus its index arrays (row
    /// indices, column pointers, fill-reducing permutation); 0 for the LU path.
    pub fn factor_bytes(&self) -> usize {
        let w = std::mem::size_of::<usize>();
        match &self.factor {
            Factor::Llt { symbolic, values } => {
                let idx = match symbolic.raw() {
                    SymbolicCholeskyRaw::Simplicial(s) => s.row_idx().len() + s.col_ptr().len(),
                    SymbolicCholeskyRaw::Supernodal(s) => {
                        s.row_idx().len() + s.col_ptr_for_row_idx().len() + s.col_ptr_for_val().len()
                    }
                };
                values.len() * std::mem::size_of::<f64>() + (idx + 2 * symbolic.nrows()) * w
            }
            Factor::Lu(_) => 0,
        }
    }

    /// True when the supernodal Cholesky variant was used (false: simplicial or LU).
    pub fn is_supernodal(&self) -> bool {
        matches!(&self.factor, Factor::Llt { symbolic, .. } if matches!(symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_)))
    }

    /// Wall time of the assembly (contacts, pruning, triplets, CSC), seconds.
    pub fn assembly_seconds(&self) -> f64 {
        self.assembly_s
    }

    /// Wall time of the factorization (symbolic + numeric), seconds.
    pub fn factor_seconds(&self) -> f64 {
        self.factor_s
    }

    /// `K` (both triangles, force per length / per radian), in the dof numbering.
    pub fn matrix(&self) -> &SparseColMat<usize, f64> {
        &self.k
    }

    /// The reference contacts, in the order of every per-contact result.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// Tags `(i, j)` of each reference contact.
    pub fn contact_tags(&self) -> &[(Tag, Tag)] {
        &self.contact_tags
    }

    /// Index of a grain's dof, `None` for a fixed or excluded grain or a removed rotation.
    pub fn dof_index(&self, tag: Tag, dof: Dof) -> Option<usize> {
        let d = self.dof_of.get(tag as usize)?[dof as usize];
        (d != NONE).then_some(d as usize)
    }

    /// The grain and dof of an unknown.
    pub fn dof_owner(&self, index: usize) -> (Tag, Dof) {
        self.owner[index]
    }

    /// Load vectors: column `c` is a unit downward force (`f_y = -1`) on grain `tags[c]`.
    pub fn unit_loads(&self, tags: &[Tag]) -> Result<Mat<f64>, StiffnessError> {
        let mut f = Mat::<f64>::zeros(self.dofs(), tags.len());
        for (c, &tag) in tags.iter().enumerate() {
            let Some(d) = self.dof_index(tag, Dof::Uy) else {
                let reason = match (self.fixed.get(tag as usize), self.why_not.get(tag as usize)) {
                    (None, _) => format!("no grain has tag {tag}"),
                    (Some(true), _) => "a fixed (bottom) grain".to_string(),
                    (_, Some(Some(why))) => format!("excluded ({why})"),
                    _ => "not in the network".to_string(),
                };
                return Err(StiffnessError::NotInSystem { tag, reason });
            };
            f[(d, c)] = -1.0;
        }
        Ok(f)
    }

    /// Solves `K u = f` for every column of `f` in one call (dof numbering; displacements
    /// in length units and radians per unit force). Each column's relative residual
    /// `|K u - f| / |f|` must be below 1e-8, else [`StiffnessError::BadSolve`] (names the
    /// grain of the column's largest load).
    pub fn solve(&self, f: &Mat<f64>) -> Result<Mat<f64>, StiffnessError> {
        let mut u = f.clone();
        match &self.factor {
            Factor::Llt { symbolic, values } => {
                let par = faer::get_global_parallelism();
                let ncols = u.ncols();
                let llt = LltRef::<'_, usize, f64>::new(symbolic, values);
                let mut mem = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(ncols, par));
                llt.solve_in_place_with_conj(Conj::No, u.as_mut(), par, MemStack::new(&mut mem));
            }
            Factor::Lu(lu) => lu.solve_in_place(u.as_mut()),
        }
        let r = &self.k * &u - f;
        for c in 0..f.ncols() {
            let fnorm = f.col(c).norm_l2();
            let res = r.col(c).norm_l2() / if fnorm > 0.0 { fnorm } else { 1.0 };
            if res.is_nan() || res > 1e-8 {
                let mut big = 0;
                for d in 0..f.nrows() {
                    if f[(d, c)].abs() > f[(big, c)].abs() {
                        big = d;
                    }
                }
                return Err(StiffnessError::BadSolve { tag: self.owner[big].0, residual: res });
            }
        }
        Ok(u)
    }

    /// The increments of every reference contact for each displacement column of `u`
    /// (same order as [`LinearNetwork::contacts`]); contacts of excluded grains get zeros.
    pub fn increments(&self, u: &Mat<f64>) -> Vec<Vec<Increment>> {
        (0..u.ncols()).map(|c| self.springs.iter().map(|s| s.increment(u.col(c))).collect()).collect()
    }

    /// For each load tag, the increments `(df_n, df_t, dF_i)` of every contact of
    /// `w.contacts()` (same order) per unit downward load on that grain.
    pub fn unit_increments(&self, tags: &[Tag]) -> Result<Vec<Vec<Increment>>, StiffnessError> {
        let u = self.solve(&self.unit_loads(tags)?)?;
        Ok(self.increments(&u))
    }

    /// For each load tag, the force-vector increment on grain `i`, `(dF_x, dF_y)`, of every
    /// contact of `w.contacts()` (same order), per unit downward load on that grain.
    pub fn unit_responses(&self, tags: &[Tag]) -> Result<Vec<Vec<(f64, f64)>>, StiffnessError> {
        Ok(self
            .unit_increments(tags)?
            .into_iter()
            .map(|col| col.into_iter().map(|d| (d.dfx, d.dfy)).collect())
            .collect())
    }

    /// The pairs of the reference's neighbour list (within the Verlet skin) that do not touch.
    pub fn gaps(&self) -> &[Gap] {
        &self.gaps
    }

    /// The smallest load `F > 0` at which the linear response `F u` (one displacement column
    /// of [`LinearNetwork::solve`] per unit load) makes an active contact open
    /// (`f_n + F df_n = 0`), reach the Coulomb limit with friction
    /// (`|f_t + F df_t| = mu (f_n + F df_n)`, from the reference `f_n`, `f_t`), or closes a gap
    /// of the neighbour list (`gap - F n . du = 0`, a new contact). Up to that load the linear
    /// response is the exact small-displacement response of the reference network; beyond it the
    /// MD response contains an opening, a slip or a new contact. `None` when nothing ever fails.
    /// Sliding contacts of the reference are skipped; gaps wider than the skin are not seen.
    pub fn first_failure(&self, u: faer::ColRef<'_, f64>) -> Option<Failure> {
        let mut best: Option<Failure> = None;
        let mut consider = |load: f64, contact: usize, kind: FailureKind| {
            if load > 0.0 && best.is_none_or(|b| load < b.load) {
                best = Some(Failure { load, contact, kind });
            }
        };
        for (k, (c, s)) in self.contacts.iter().zip(&self.springs).enumerate() {
            if !s.active || c.force.sliding {
                continue;
            }
            let d = s.increment(u);
            let (fn0, ft0) = (c.force.f_n, c.force.ft);
            if d.dfn < 0.0 {
                consider(-fn0 / d.dfn, k, FailureKind::Opens);
            }
            if self.mu > 0.0 {
                // f_t + F df_t = +-mu (f_n + F df_n)  =>  F = (+-mu f_n - f_t) / (df_t -+ mu df_n).
                for sign in [1.0, -1.0] {
                    let den = d.dft - sign * self.mu * d.dfn;
                    if den != 0.0 {
                        consider((sign * self.mu * fn0 - ft0) / den, k, FailureKind::Slides);
                    }
                }
            }
        }
        for (k, gp) in self.gaps.iter().enumerate() {
            let x = |a: usize| if gp.dofs[a] == NONE { 0.0 } else { u[gp.dofs[a] as usize] };
            let opening = gp.nx * (x(0) - x(2)) + gp.ny * (x(1) - x(3));
            if opening < 0.0 {
                consider(gp.gap / -opening, k, FailureKind::Closes);
            }
        }
        best
    }

    /// The reference contacts with the force vectors of the linear response to a load
    /// `scale` times the unit load of `response` (one column of [`LinearNetwork::unit_responses`]):
    /// `F_i = F_i,ref + scale dF_i`, expressed in the reference frame (`f_n = F_i . n`,
    /// `f_t = F_i . t` with the reference `n`, `t`), so that a probe reading `f_n n + f_t t`
    /// sees the linear loaded force vector. Positions, normals and overlaps are the reference ones.
    pub fn loaded_contacts(&self, response: &[(f64, f64)], scale: f64) -> Vec<Contact> {
        self.contacts
            .iter()
            .zip(response)
            .map(|(c, &(dx, dy))| {
                let f = &c.force;
                let (tx, ty) = (-f.ny, f.nx);
                let fx = f.f_n * f.nx + f.ft * tx + scale * dx;
                let fy = f.f_n * f.ny + f.ft * ty + scale * dy;
                let mut out = *c;
                out.force.f_n = fx * f.nx + fy * f.ny;
                out.force.ft = fx * tx + fy * ty;
                out
            })
            .collect()
    }
}

/// Sparse Cholesky of the lower triangle of `k` (AMD ordering; what `sp_cholesky(Side::Lower)`
/// does, through the low-level API so that the factor's size and the fill-reducing
/// permutation are at hand): a non-positive pivot is mapped back to its grain and dof.
fn cholesky(
    k: &SparseColMat<usize, f64>,
    supernodal: Option<bool>,
    owner: &[(Tag, Dof)],
) -> Result<Factor, StiffnessError> {
    use faer::linalg::cholesky::llt::factor::LltError;
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: match supernodal {
            None => SupernodalThreshold::AUTO,
            Some(true) => SupernodalThreshold::FORCE_SUPERNODAL,
            Some(false) => SupernodalThreshold::FORCE_SIMPLICIAL,
        },
        ..Default::default()
    };
    let symbolic = factorize_symbolic_cholesky(k.symbolic(), Side::Lower, SymmetricOrdering::Amd, params)
        .map_err(|e| StiffnessError::Faer(format!("symbolic Cholesky: {e:?}")))?;
    let mut values = vec![0.0f64; symbolic.len_val()];
    let par = faer::get_global_parallelism();
    let mut mem = MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
        .map_err(|e| StiffnessError::Faer(format!("Cholesky scratch: {e:?}")))?;
    let result = symbolic
        .factorize_numeric_llt(
            &mut values,
            k.as_ref(),
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map(|_| ());
    match result {
        Ok(()) => Ok(Factor::Llt { symbolic, values }),
        Err(LltError::NonPositivePivot { index }) => {
            // faer 0.24.4 reports the simplicial pivot 1-based (`k + 1`) and the supernodal
            // one 0-based, both in the permuted order: position p is original dof perm_fwd[p].
            let p = match symbolic.raw() {
                SymbolicCholeskyRaw::Simplicial(_) => index.saturating_sub(1),
                SymbolicCholeskyRaw::Supernodal(_) => index,
            };
            let p = p.min(owner.len() - 1);
            let orig = symbolic.perm().map(|perm| perm.arrays().0[p]).unwrap_or(p);
            let (tag, dof) = owner[orig];
            Err(StiffnessError::NotPositiveDefinite { tag, dof: dof.name(), pivot: orig })
        }
    }
}
