//! The static end of a relaxation: once a layer has stopped changing contacts and slipping,
//! its remaining motion is the damped oscillation of a linear elastic network, whose rest
//! state is the solution of `K u = R`. Newton iterations on that network land on it directly
//! instead of waiting for the slowest modes to decay, which with contact damping alone takes
//! most of a response run's steps (figures in PERF.md).
//!
//! # One iteration
//! With every velocity zeroed, the engine's force evaluation gives the static residual
//! `R_i = sum_c F_c + F_ext - (0, m g)` and torque `sum_c -r f_t` of every mobile grain
//! (the dashpots see no velocity). `K` is the stiffness matrix of [`LinearNetwork`]
//! (`K = -dF/du`, normal pre-stress included), so `u = K^-1 R` cancels `R` to first order:
//! every mobile grain moves by `(u_x, u_y)`, and the tangential history of every touching pair
//! grows by the contact point's slip `a_t = t . (u_i - u_j) - (r_i theta_i + r_j theta_j)`,
//! exactly what the engine's `s += v_t dt` accumulates along a path with that end point. The
//! residual is then re-evaluated with the engine's own contact law; `K` is kept while each
//! iteration divides the largest residual by at least 10, and re-assembled otherwise.
//!
//! # Contacts that form or open, and when the result is refused
//! A pair that comes into contact (or leaves it) at an iterate does so under the engine's own
//! law, as it would in MD on the way to rest: a new contact starts with no tangential history,
//! an opened one loses it, and the next iteration assembles the new network. The solve is
//! refused (and the world left as it was) when the network has grains it cannot hold
//! (rattlers, one contact), when the residual does not fall below the tolerance within the
//! iterations allowed, or, by the [`Slips`] rule, when contacts are at the Coulomb limit.
//! After a refusal the relaxation continues by MD.
//!
//! # Contacts creeping at the Coulomb limit ([`Slips::Finish`])
//! The engine's law evaluated at rest is a return mapping: the trial force `f_t = -kt s` of a
//! contact whose `|f_t|` exceeds `mu f_n` is cut to `sign(f_t) mu f_n` and `s` to
//! `-f_t / kt`, so a contact at the limit at an iterate slips by exactly what the iterate's
//! displacement asks beyond the cone, as in MD. Its consistent tangent is
//! `df_t = sign(f_t) mu df_n` while it keeps sliding and `df_t = -kt a_t` once it unloads;
//! `K` is assembled with `kt` at every contact (the elastic tangent, an initial-stiffness
//! modified Newton, [`Options::sliding_springs`]): `K` is then the sticking network's,
//! symmetric and positive definite wherever the solve of a layer that does not slide is, the
//! step is exact for a contact that unloads into the cone, and the iterates converge linearly
//! at one that keeps sliding (its spring resists a slip the return mapping then grants).
//! `kt = 0` at the contacts at the limit (the assembly's default) fails where a grain is held
//! in some direction by sliding contacts only: `K` has a zero or negative pivot there
//! (measured on paper-1600 responses). Without a contact at the limit the two assemblies are
//! the same matrix, so a [`Slips::Refused`] solve is unchanged. The solve is accepted only
//! when the residual is below the tolerance **and** no contact is within
//! [`Slips::Finish`]'s margin of the cone at the end (SPEC: a contact at the limit slides):
//! a state held by a contact at `|f_t| = mu f_n` is refused, and MD goes on.
//!
//! Why the end state is MD's (the path assumption). In a quasi-static MD creep (kinetic
//! energy negligible, as the policy asks) a contact slides while the cone binds and stops at
//! the moment `t*` it unloads; its end force is `f_t(end) = sign mu f_n(t*) + kt da_t(t* ->
//! end)`. The Newton iterates are such a path too, with the slip ending at the last iterate
//! `k*` at which the contact was cut: `f_t(end) = sign mu f_n(k*) + kt da_t(k* -> end)`.
//! Both paths end in the same equilibrium of the same network when the slip of every contact
//! keeps one direction and ends once (monotonic loading: the contact slides, then sticks for
//! good), and then the two end forces differ only through `f_n(t*)` against `f_n(k*)`: by at
//! most `mu |df_n|`, `df_n` the change of the contact's normal force over the solve, itself
//! of the order of the residual the solve removes (the first iterate carries most of it, and
//! the cut happens there). This is why a solve is tried only on a layer whose kinetic energy
//! and contact set have settled. It is **not** MD's when a slip reverses (a contact slides
//! one way, then the other), or slides, sticks and slides again along MD's path, or when
//! MD's inertia carries a contact past the cone the quasi-static path stays inside: those
//! slips the iterates do not follow, and the two end states differ by their plastic slip.
//! `tests/statics.rs` checks the end state against MD brought to rest on layers whose old
//! solve was refused.

use crate::engine::{Friction, World};
use crate::stress::stiffness::{Dof, LinearNetwork, Options, StiffnessError};
use faer::Mat;

/// What a static solve does with contacts at the Coulomb limit (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slips {
    /// Refused as soon as a contact is at the limit, at the start or at any iterate.
    Refused,
    /// Contacts at the limit slip inside the solve under the engine's return mapping; the
    /// end state is refused when a contact has `mu f_n - |f_t|` at or below the force
    /// tolerance: within the residual the solve leaves, a force change MD still makes could
    /// put it on the cone.
    Finish,
}

/// What a static solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StaticSolve {
    /// Newton iterations (solves of `K u = R`).
    pub iterations: u32,
    /// Assemblies and factorizations of `K`.
    pub factorizations: u32,
    /// Largest residual force on a mobile grain before the first iteration (force units).
    pub residual_before: f64,
    /// The same after the last iteration.
    pub residual_after: f64,
    /// Largest displacement of a grain over all iterations (length units).
    pub max_displacement: f64,
    /// Iterations after which the set of touching pairs had changed (a contact formed or
    /// opened on the way to the static state; the network is then re-assembled).
    #[serde(default)]
    pub contact_changes: u32,
}

/// Why a static solve was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// Mobile grains the contact network cannot hold (rattlers, grains with one contact).
    #[error("{0} mobile grains cannot be held by the network (rattlers or one contact)")]
    Unheld(usize),
    /// Contacts at the Coulomb limit at an iterate ([`Slips::Refused`]) or at the solved
    /// state ([`Slips::Finish`]): the end of a slip depends on the path.
    #[error("{0} contacts slide at the static state")]
    Slides(u32),
    /// The residual force stayed above the tolerance within the iterations allowed.
    #[error("the residual {residual:e} did not fall below {tolerance:e} in {iterations} iterations")]
    NotConverged {
        /// Largest residual force on a mobile grain after the last iteration (force units).
        residual: f64,
        /// Residual force asked for (force units).
        tolerance: f64,
        /// Newton iterations done.
        iterations: u32,
    },
    /// The stiffness matrix could not be assembled or factorized.
    #[error("stiffness matrix: {0}")]
    Stiffness(#[from] StiffnessError),
}

/// Largest net force `|(f_x, f_y)|` on a mobile grain of the last force evaluation.
fn max_residual<F: Friction>(w: &World<F>) -> f64 {
    let g = w.grains();
    (0..g.len()).filter(|&k| !g.is_fixed(k)).map(|k| g.fx[k].hypot(g.fy[k])).fold(0.0, f64::max)
}

/// Zeroes every velocity and evaluates the static forces.
fn at_rest<F: Friction>(w: &mut World<F>) {
    w.stop_motion();
    w.evaluate_forces();
}

/// The residual `(f_x, f_y, torque)` of every dof of `net`, from the last force evaluation.
fn residual<F: Friction>(w: &World<F>, net: &LinearNetwork) -> Mat<f64> {
    let g = w.grains();
    let mut r = Mat::<f64>::zeros(net.dofs(), 1);
    for d in 0..net.dofs() {
        let (tag, dof) = net.dof_owner(d);
        let row = g.row_of[tag as usize] as usize;
        r[(d, 0)] = match dof {
            Dof::Ux => g.fx[row],
            Dof::Uy => g.fy[row],
            Dof::Theta => g.torque[row],
        };
    }
    r
}

/// Moves the grains by the displacements `u` (dof numbering of `net`), adding each touching
/// pair's slip to its tangential history ([`World::displace`]). Returns the largest grain
/// displacement.
fn displace<F: Friction>(w: &mut World<F>, net: &LinearNetwork, u: &Mat<f64>) -> f64 {
    let mut du = vec![[0.0f64; 3]; w.grains().len()];
    for d in 0..net.dofs() {
        let (tag, dof) = net.dof_owner(d);
        du[tag as usize][dof as usize] = u[(d, 0)];
    }
    w.displace(&du)
}

/// Contacts whose round-off errors add up in one grain's net force, in [`roundoff_floor`]
/// (a disk in 2D touches at most six equal neighbours; two more for margin).
pub const ROUNDOFF_CONTACTS: f64 = 8.0;

/// The smallest net force a static solve can be asked to reach on `w` (force units):
/// `ROUNDOFF_CONTACTS kn eps max(|x|, |y|)`. A contact's overlap `r_i + r_j - |x_i - x_j|` is
/// computed from coordinates stored to a relative `eps = 2.2e-16`, so its force carries a
/// round-off of `kn eps max|x|`, and a grain's net force the sum of its contacts'. Below
/// that no iterate can land, whatever the solver (on a layer ten times wider than
/// `paper-6400`, `W = 2133`: `3.8e-9` force units against a response's `~1e-10` asked).
pub fn roundoff_floor<F: Friction>(w: &World<F>) -> f64 {
    let g = w.grains();
    let extent = g.x.iter().chain(&g.y).fold(0.0f64, |m, v| m.max(v.abs()));
    ROUNDOFF_CONTACTS * w.dynamics().law.kn * f64::EPSILON * extent
}

/// Brings `w` to the static equilibrium of its current contact network by Newton iterations,
/// until the largest net force on a mobile grain is at most `force_tol` (force units), within
/// `max_iterations` solves. When `force_tol` is below the round-off floor [`roundoff_floor`],
/// a residual at or below the floor that an iteration no longer halves (or that the last
/// iteration allowed leaves) is accepted: the iterates have reached round-off. Contacts at
/// the Coulomb limit are handled by `slips`. On success every velocity is zero and the
/// forces are evaluated; on a [`Refusal`] `w` is unchanged.
pub fn solve_static<F: Friction>(
    w: &mut World<F>,
    force_tol: f64,
    max_iterations: u32,
    slips: Slips,
) -> Result<StaticSolve, Refusal> {
    let mut trial = w.clone();
    let out = iterate(&mut trial, force_tol, roundoff_floor(w), max_iterations, slips)?;
    if slips == Slips::Finish {
        match near_the_cone(&trial, force_tol) {
            0 => {}
            n => return Err(Refusal::Slides(n)),
        }
    }
    *w = trial;
    Ok(out)
}

/// Contacts of the last force evaluation at the Coulomb limit or within `margin` (force
/// units) of it: `mu f_n - |f_t| <= margin` (none without friction).
fn near_the_cone<F: Friction>(w: &World<F>, margin: f64) -> u32 {
    if !F::ON {
        return 0;
    }
    let mu = w.dynamics().law.mu;
    w.contacts().iter().filter(|c| c.force.sliding || mu * c.force.f_n - c.force.ft.abs() <= margin).count() as u32
}

fn iterate<F: Friction>(
    w: &mut World<F>,
    force_tol: f64,
    floor: f64,
    max_iterations: u32,
    slips: Slips,
) -> Result<StaticSolve, Refusal> {
    at_rest(w);
    let slides = |w: &World<F>| -> Result<(), Refusal> {
        match (slips, w.last_counts().sliding) {
            (Slips::Refused, n) if n > 0 => Err(Refusal::Slides(n)),
            _ => Ok(()),
        }
    };
    slides(w)?;
    let mut touching = w.last_counts().touching;
    let mut out = StaticSolve { residual_before: max_residual(w), ..StaticSolve::default() };
    let mut residual_now = out.residual_before;
    let mut net: Option<LinearNetwork> = None;
    while residual_now > force_tol {
        if out.iterations == max_iterations {
            return Err(Refusal::NotConverged {
                residual: residual_now,
                tolerance: force_tol,
                iterations: max_iterations,
            });
        }
        let network = match net.take() {
            Some(n) => n,
            None => {
                let elastic = Options { sliding_springs: true, ..Options::default() };
                let n = match LinearNetwork::assemble_with(w, elastic) {
                    Err(StiffnessError::Empty) => {
                        let g = w.grains();
                        return Err(Refusal::Unheld((0..g.len()).filter(|&k| !g.is_fixed(k)).count()));
                    }
                    other => other?,
                };
                if !n.excluded().is_empty() {
                    return Err(Refusal::Unheld(n.excluded().len()));
                }
                out.factorizations += 1;
                n
            }
        };
        let u = network.solve(&residual(w, &network))?;
        out.max_displacement = out.max_displacement.max(displace(w, &network, &u));
        out.iterations += 1;
        at_rest(w);
        slides(w)?;
        let previous = residual_now;
        residual_now = max_residual(w);
        if residual_now <= floor && (residual_now > 0.5 * previous || out.iterations == max_iterations) {
            // At round-off: no iterate can do better.
            break;
        }
        if w.last_counts().touching != touching {
            // A contact formed or opened: the next iteration assembles the new network.
            touching = w.last_counts().touching;
            out.contact_changes += 1;
        } else if residual_now <= 0.1 * previous {
            // Keep the factor while it converges fast; a slow step asks for a fresh Jacobian.
            net = Some(network);
        }
    }
    out.residual_after = residual_now;
    Ok(out)
}
