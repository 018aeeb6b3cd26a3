//! Stress response of a 2D elastic layer to a point load (the paper's announced comparison),
//! and its fit to measured profiles. Depends on no grain: the media and boundary conditions
//! ([`medium`]), their lab-frame stiffness and its rotation ([`stiffness`]), the characteristic
//! roots ([`mod@roots`]), the per-wavenumber solution ([`mod@fourier`]), the layer's profiles
//! and peak ([`layer`]), the least-squares fit ([`mod@fit`]).
//!
//! # Problem
//! A layer `0 <= z <= h` (z = depth below the free top surface, as in the paper) of a 2D
//! linear elastic medium rests on a rigid bottom at `z = h`. A vertical point force `F0`
//! pushes down on the top at `x = 0`. Stresses are **compression positive**, like the line
//! probes of SPEC section 6: `sigma_zz` is the downward force per length that the material
//! above a horizontal line exerts on the material below, `sigma_xz` the force in `+x` on the
//! same line, `sigma_xx` the force in `+x` that the material left of a vertical line exerts on
//! the right. Boundary conditions:
//! * top `z = 0`: `sigma_zz = F0 delta(x)`, `sigma_xz = 0`;
//! * bottom `z = h`: [`Bottom::NoSlip`] `u_x = u_z = 0`, or [`Bottom::Frictionless`]
//!   `u_z = 0`, `sigma_xz = 0`.
//!
//! # 2D elasticity, not plane strain
//! A disk packing is a 2D medium: stress is force per length, there is no third direction to
//! constrain. We use the genuinely 2D constitutive law `sigma = C : eps` with 2D constants
//! (2D Voigt notation, axes x and z):
//! `sigma_xx = c11 e_xx + c13 e_zz`, `sigma_zz = c13 e_xx + c33 e_zz`, `sigma_xz = 2 c55 e_xz`.
//! The isotropic 2D medium has Lame constants `lambda`, `mu`, Poisson ratio
//! `nu = lambda / (lambda + 2 mu)` in `(-1, 1)` and Young modulus `E = 4 mu (lambda + mu) / (lambda + 2 mu)`:
//! `c11 = c33 = E / (1 - nu^2)`, `c13 = nu c11`, `c55 = (1 - nu) c11 / 2`. An orthotropic
//! medium whose axes are turned from x, z ([`Medium::RotatedOrthotropic`]) is, in the lab, the
//! general 2D anisotropic medium with the couplings `c15`, `c35` of the shear to `e_xx`, `e_zz`
//! ([`Stiffness`]); it has no `x -> -x` symmetry, so its profiles are not even. These are the
//! equations of **plane stress** with `(E, nu)` read as the 2D constants. (Plane strain with a 3D
//! ratio `nu3` is the same medium with `nu = nu3 / (1 - nu3)`; [`plane_strain_to_2d`].)
//!
//! # What the stresses depend on
//! A prescribed-load problem is invariant under scaling all `c_ij` by one factor, so the
//! stresses depend only on the ratios `c33/c11`, `c13/c11`, `c55/c11` (isotropic: on `nu`
//! alone; with the frictionless bottom not even on `nu`, because that layer is the mirror half
//! of a traction-only layer of thickness `2h`). They scale as `F0 / h`: everything here is
//! `h sigma / F0` as a function of `x/h`, `z/h`, `l/h`.
//!
//! # Method
//! Per wavenumber `k`, the general solution is a combination of four exponential solutions
//! (see [`mod@fourier`]); the four boundary conditions are a 4x4 complex linear system solved with
//! faer. The transforms are inverted by Gauss-Legendre quadrature on `k in [0, K]` (a real
//! field has `f^(-k) = conj f^(k)`):
//! `h sigma_zz / F0 = (1/pi) int_0^K Re(S(k) e^{ikx}) sinc(k l / 2) dk` (k in 1/h),
//! `h sigma_xx / F0` likewise with `X(k)`, `h sigma_xz / F0` with `i T(k)`; for an orthotropic
//! medium with axes x, z, `S`, `T`, `X` are real: `S cos(kx)`, `-T sin(kx)`, `X cos(kx)`.
//! The point load's transform is constant, but at a depth `z > 0` every term of the solution
//! decays at least like `e^{-k Re(q_min) z}` (`q_min` the smallest characteristic root,
//! 1 for isotropic media), so the integral converges absolutely; `K = 46 / (Re(q_min) z)`
//! truncates it below `1e-18` of the peak. The surface `z = 0` itself (a delta) is refused.
//! `sinc(k l / 2) = sin(k l/2) / (k l/2)` is the transform of the line probe's window
//! `[x - l/2, x + l/2)` (average over the window); `l = 0` is the point value. The same
//! x-window is applied to `sigma_xx` (the DEM's vertical probe averages over depth instead).
//! Global equilibrium is exact, for every medium and both bottoms: the `k = 0` mode is
//! `S = 1`, `T = 0` at every depth, i.e. `int sigma_zz dx = F0` and `int sigma_xz dx = 0`
//! (the forces on the part of the layer above depth z), and `dS/dk = 0` at `k = 0`, i.e.
//! `int x sigma_zz dx = 0` (its moment about the point `(0, z)` under the load, which the
//! shear tractions on the cut do not load): a tilted medium skews the profile but keeps its
//! mean under the load.
//!
//! # Reference values (unsmoothed, 2D Poisson ratio)
//! The reference numbers are the **unsmoothed** (`l = 0`) bottom stress with the **2D**
//! (plane-stress) Poisson ratio: for `nu = 1/3` on the no-slip bottom,
//! `h sigma_zz(0, h) / F0 = 0.81052` (0.811) with full width at half maximum
//! `1.11909 h` (1.12); on the frictionless bottom `0.91949` (0.920), width
//! `1.06870 h` (1.07), for every `nu`. The other readings do not match: with the
//! paper's window `l = 0.77 h` the peaks are `0.7252` (width `1.2704 h`) and `0.8162`
//! (`1.2149 h`); plane strain with `nu3 = 1/3` (2D `nu = 1/2`) gives `0.8069` (`1.1032 h`).
//! See `tests/elastic.rs`, which also checks these against independent computations.

pub mod fit;
pub mod fourier;
pub mod layer;
pub mod medium;
pub mod roots;
pub mod stiffness;

pub use fit::{Fit, MediumKind, fit};
pub use fourier::FourierStress;
pub use layer::{Peak, Profiles, fourier, peak, response};
pub use medium::{Bottom, ElasticError, Medium, plane_strain_to_2d};
pub use stiffness::Stiffness;
