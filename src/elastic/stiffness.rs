//! The 2D Voigt stiffness of a medium in the lab axes (x horizontal, z depth), and its
//! rotation from a medium's own (material) axes.

/// A general 2D anisotropic stiffness in the lab axes, 2D Voigt notation (index 1 = xx,
/// 3 = zz, 5 = xz with the engineering shear `gamma = 2 e_xz`), any one unit of force per
/// length:
/// `sigma_xx = c11 e_xx + c13 e_zz + c15 gamma`,
/// `sigma_zz = c13 e_xx + c33 e_zz + c35 gamma`,
/// `sigma_xz = c15 e_xx + c35 e_zz + c55 gamma`.
/// `c15 = c35 = 0` is the orthotropic medium with axes x, z (mirror symmetric in x and in z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stiffness {
    /// `c11`.
    pub c11: f64,
    /// `c13`.
    pub c13: f64,
    /// `c15` (couples `e_xx` and the shear).
    pub c15: f64,
    /// `c33`.
    pub c33: f64,
    /// `c35` (couples `e_zz` and the shear).
    pub c35: f64,
    /// `c55`.
    pub c55: f64,
}

impl Stiffness {
    /// The orthotropic stiffness with axes x, z.
    pub fn orthotropic(c11: f64, c33: f64, c13: f64, c55: f64) -> Stiffness {
        Stiffness { c11, c13, c15: 0.0, c33, c35: 0.0, c55 }
    }

    /// The lab stiffness of the orthotropic medium `(c11, c33, c13, c55)` (constants in its own
    /// axes 1, 3) whose axis 3 is turned by `theta` (radians) from the depth axis z towards +x,
    /// i.e. lies along `(sin theta, cos theta)` in `(x, z)`, and axis 1 along
    /// `(cos theta, -sin theta)` (the convention of the fabric's `angle_deg`). With
    /// `c = cos theta`, `s = sin theta`, `a = c13 + 2 c55`, `b = c11 + c33 - 2 a` (the tensor
    /// rule `C'_ijkl = R_ia R_jb R_kc R_ld C_abcd`, `R` the columns of the two axes):
    /// * `c11' = c11 c^4 + c33 s^4 + 2 a s^2 c^2`,
    /// * `c33' = c11 s^4 + c33 c^4 + 2 a s^2 c^2`,
    /// * `c13' = c13 + b s^2 c^2`, `c55' = c55 + b s^2 c^2`,
    /// * `c15' = s c (c33 s^2 - c11 c^2 + a (c^2 - s^2))`,
    /// * `c35' = s c (c33 c^2 - c11 s^2 - a (c^2 - s^2))`.
    ///
    /// `theta = 0` gives the constants back exactly; `theta = 90 deg` exchanges `c11` and `c33`;
    /// `-theta` flips the signs of `c15` and `c35` (the mirror image `x -> -x`); an isotropic
    /// medium (`c11 = c33 = a`, so `b = 0`) is unchanged.
    pub fn rotated_orthotropic(c11: f64, c33: f64, c13: f64, c55: f64, theta: f64) -> Stiffness {
        let (s, c) = theta.sin_cos();
        let (s2, c2) = (s * s, c * c);
        let a = c13 + 2.0 * c55;
        let b = c11 + c33 - 2.0 * a;
        let sc2 = s2 * c2;
        Stiffness {
            c11: c11 * c2 * c2 + c33 * s2 * s2 + 2.0 * a * sc2,
            c13: c13 + b * sc2,
            c15: s * c * (c33 * s2 - c11 * c2 + a * (c2 - s2)),
            c33: c11 * s2 * s2 + c33 * c2 * c2 + 2.0 * a * sc2,
            c35: s * c * (c33 * c2 - c11 * s2 - a * (c2 - s2)),
            c55: c55 + b * sc2,
        }
    }

    /// True if `c15 = c35 = 0` exactly: the medium is symmetric under `x -> -x` and `z -> -z`.
    pub fn is_orthotropic(&self) -> bool {
        self.c15 == 0.0 && self.c35 == 0.0
    }
}
