//! Elastic media (isotropic, orthotropic and rotated orthotropic 2D constants), the bottom
//! conditions, and the errors of the elastic solutions.

use crate::elastic::stiffness::Stiffness;
use serde::Serialize;

/// Condition at the rigid bottom `z = h`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Bottom {
    /// Glued bottom: `u_x = u_z = 0` at `z = h`.
    NoSlip,
    /// Frictionless bottom: `u_z = 0`, `sigma_xz = 0` at `z = h`.
    Frictionless,
}

impl Bottom {
    /// `no-slip` or `frictionless`.
    pub fn name(self) -> &'static str {
        match self {
            Bottom::NoSlip => "no-slip",
            Bottom::Frictionless => "frictionless",
        }
    }
}

/// The elastic medium (2D constants, see the module documentation). Any positive overall
/// scale of the constants gives the same stresses.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Medium {
    /// Isotropic 2D medium of 2D Poisson ratio `nu` in `(-1, 1)`.
    Isotropic {
        /// 2D Poisson ratio `nu = lambda / (lambda + 2 mu)`, dimensionless.
        nu: f64,
    },
    /// Orthotropic 2D medium with symmetry axes x (horizontal) and z (vertical), 2D Voigt
    /// stiffnesses (any one unit of force per length): `sigma_xx = c11 e_xx + c13 e_zz`,
    /// `sigma_zz = c13 e_xx + c33 e_zz`, `sigma_xz = 2 c55 e_xz`. Must be positive definite
    /// (`c11, c33, c55 > 0`, `c13^2 < c11 c33`) with `c13 + c55 != 0` (the decoupled case is
    /// not supported). Isotropic when `c11 = c33 = c13 + 2 c55` (then `nu = c13 / c11`).
    Orthotropic {
        /// Horizontal stiffness `c11 = sigma_xx / e_xx` at `e_zz = 0`.
        c11: f64,
        /// Vertical stiffness `c33 = sigma_zz / e_zz` at `e_xx = 0`.
        c33: f64,
        /// Cross term `c13`.
        c13: f64,
        /// Shear stiffness `c55 = sigma_xz / (2 e_xz)`.
        c55: f64,
    },
    /// The orthotropic medium `(c11, c33, c13, c55)` (same conditions, constants in its own axes
    /// 1, 3) with its axes turned by `theta_deg` from the lab axes: axis 3 along
    /// `(sin theta, cos theta)` in `(x, z)`, i.e. measured from the depth axis z towards +x, like
    /// the fabric's `angle_deg`. In the lab it is a general anisotropic medium
    /// ([`Stiffness::rotated_orthotropic`]); `theta_deg = 0` is [`Medium::Orthotropic`], 90 the
    /// orthotropic medium with `c11` and `c33` exchanged, `-theta_deg` the mirror image `x -> -x`.
    RotatedOrthotropic {
        /// Stiffness along axis 1.
        c11: f64,
        /// Stiffness along axis 3 (vertical at `theta_deg = 0`).
        c33: f64,
        /// Cross term `c13`.
        c13: f64,
        /// Shear stiffness `c55`.
        c55: f64,
        /// Angle of axis 3 from the depth axis z towards +x, degrees.
        theta_deg: f64,
    },
}

impl Medium {
    /// The isotropic medium of 2D Poisson ratio `nu`.
    pub fn isotropic(nu: f64) -> Medium {
        Medium::Isotropic { nu }
    }

    /// Validated constants divided by `c11`: `(c33/c11, c13/c11, c55/c11)` (in the medium's own
    /// axes for [`Medium::RotatedOrthotropic`]).
    pub fn ratios(&self) -> Result<(f64, f64, f64), ElasticError> {
        match *self {
            Medium::Isotropic { nu } => {
                if !(nu.is_finite() && nu > -1.0 && nu < 1.0) {
                    return Err(ElasticError::Medium(format!("nu = {nu}: the 2D Poisson ratio must be in (-1, 1)")));
                }
                Ok((1.0, nu, 0.5 * (1.0 - nu)))
            }
            Medium::Orthotropic { c11, c33, c13, c55 } => orthotropic_ratios(c11, c33, c13, c55),
            Medium::RotatedOrthotropic { c11, c33, c13, c55, theta_deg } => {
                if !(theta_deg.is_finite() && theta_deg.abs() <= 180.0) {
                    return Err(ElasticError::Medium(format!(
                        "theta = {theta_deg} deg: the axes' angle must be finite, in [-180, 180]"
                    )));
                }
                orthotropic_ratios(c11, c33, c13, c55)
            }
        }
    }

    /// The validated stiffness in the lab axes divided by the reference modulus `c11` (of the
    /// medium's own axes; `E / (1 - nu^2)` for the isotropic medium).
    pub fn stiffness(&self) -> Result<Stiffness, ElasticError> {
        let (c33, c13, c55) = self.ratios()?;
        Ok(match *self {
            Medium::RotatedOrthotropic { theta_deg, .. } => {
                Stiffness::rotated_orthotropic(1.0, c33, c13, c55, theta_deg.to_radians())
            }
            _ => Stiffness::orthotropic(1.0, c33, c13, c55),
        })
    }
}

/// `(c33/c11, c13/c11, c55/c11)` of valid orthotropic constants.
fn orthotropic_ratios(c11: f64, c33: f64, c13: f64, c55: f64) -> Result<(f64, f64, f64), ElasticError> {
    if ![c11, c33, c13, c55].iter().all(|v| v.is_finite()) {
        return Err(ElasticError::Medium(format!(
            "c11 = {c11}, c33 = {c33}, c13 = {c13}, c55 = {c55}: constants must be finite"
        )));
    }
    if !(c11 > 0.0 && c33 > 0.0 && c55 > 0.0 && c13 * c13 < c11 * c33) {
        return Err(ElasticError::Medium(format!(
            "c11 = {c11}, c33 = {c33}, c13 = {c13}, c55 = {c55}: not positive definite \
             (need c11, c33, c55 > 0 and c13^2 < c11 c33)"
        )));
    }
    if (c13 + c55).abs() <= 1e-9 * (c11 * c33).sqrt() {
        return Err(ElasticError::Medium(format!(
            "c13 = {c13}, c55 = {c55}: c13 + c55 = 0 (decoupled medium) is not supported"
        )));
    }
    Ok((c33 / c11, c13 / c11, c55 / c11))
}

/// 2D Poisson ratio of the plane-strain medium of 3D Poisson ratio `nu3`: `nu3 / (1 - nu3)`.
pub fn plane_strain_to_2d(nu3: f64) -> f64 {
    nu3 / (1.0 - nu3)
}

/// Why an elastic response could not be computed. One line, naming the bad value.
#[derive(Debug, thiserror::Error)]
pub enum ElasticError {
    /// Invalid or unsupported elastic constants.
    #[error("elastic medium: {0}")]
    Medium(String),
    /// Invalid geometry: `h`, `z`, `l` or an `x`.
    #[error("elastic geometry: {0}")]
    Geometry(String),
    /// The 4x4 system was singular (non-finite solution) at this `k h`.
    #[error("elastic solution: singular 4x4 system at k h = {kh}")]
    Singular {
        /// Dimensionless wavenumber `k h`.
        kh: f64,
    },
    /// Invalid data given to [`fit()`].
    #[error("elastic fit: {0}")]
    Data(String),
}
