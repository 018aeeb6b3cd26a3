//! The fabric tensor of a contact network: the second moment of the contact normals, its
//! anisotropy and principal direction, plain and weighted by the normal forces.

use crate::engine::Contact;
use serde::{Deserialize, Serialize};

/// The fabric tensor `F_ab = sum_c w_c n_a n_b / sum_c w_c` over contacts `c` with unit
/// normals `n`, in the paper's axes (`x` horizontal, `z` depth, down), with its eigen-analysis.
///
/// `trace F = 1`; an isotropic network has `F = I/2`. `anisotropy = lambda_1 - lambda_2 =
/// sqrt((F_xx - F_zz)^2 + 4 F_xz^2)` (0 isotropic, 1 all normals along one axis), and
/// `angle_deg` the direction of the major axis (eigenvector of `lambda_1`) measured from the
/// depth axis `z` towards `+x`, in `(-90, 90]` degrees: positive when the contacts are
/// aligned with a grain that moves down and towards `+x` (`tan 2 angle = 2 F_xz / (F_zz - F_xx)`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fabric {
    /// Contacts counted.
    pub contacts: usize,
    /// `<n_x n_x>`.
    pub f_xx: f64,
    /// `<n_x n_z>` (`n_z = -n_y`, depth axis down).
    pub f_xz: f64,
    /// `<n_z n_z>`.
    pub f_zz: f64,
    /// `lambda_1 - lambda_2`, in `[0, 1]`.
    pub anisotropy: f64,
    /// Major axis from the depth axis towards `+x`, degrees in `(-90, 90]`.
    pub angle_deg: f64,
}

impl Fabric {
    /// The fabric of unit normals `(n_x, n_y)` (simulation axes, `y` up) with weights `w`;
    /// `None` without any weight.
    pub fn of_normals(normals: impl IntoIterator<Item = ((f64, f64), f64)>) -> Option<Fabric> {
        let (mut count, mut sum_w, mut xx, mut xz, mut zz) = (0usize, 0.0, 0.0, 0.0, 0.0);
        for ((nx, ny), w) in normals {
            let nz = -ny;
            count += 1;
            sum_w += w;
            xx += w * nx * nx;
            xz += w * nx * nz;
            zz += w * nz * nz;
        }
        if sum_w <= 0.0 {
            return None;
        }
        let (f_xx, f_xz, f_zz) = (xx / sum_w, xz / sum_w, zz / sum_w);
        let anisotropy = ((f_xx - f_zz).powi(2) + 4.0 * f_xz * f_xz).sqrt();
        // The major axis (cos a along z, sin a along x) maximises F_zz cos^2 + 2 F_xz sin cos + F_xx sin^2.
        let mut angle_deg = 0.5 * (2.0 * f_xz).atan2(f_zz - f_xx).to_degrees();
        if angle_deg <= -90.0 {
            angle_deg += 180.0;
        }
        Some(Fabric { contacts: count, f_xx, f_xz, f_zz, anisotropy, angle_deg })
    }
}

/// The contact fabric of a static state: every contact counted once ([`FabricPair::contacts`]),
/// and weighted by its normal force `f_n` ([`FabricPair::force_weighted`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FabricPair {
    /// Every contact with weight 1.
    pub contacts: Fabric,
    /// Every contact with weight `f_n` (force units; contacts without force do not count).
    pub force_weighted: Fabric,
}

/// The fabric of `contacts` (the pairs with overlap > 0 of a state); `None` without contacts.
pub fn fabric(contacts: &[Contact]) -> Option<FabricPair> {
    let normals = || contacts.iter().map(|c| (c.force.nx, c.force.ny));
    Some(FabricPair {
        contacts: Fabric::of_normals(normals().map(|n| (n, 1.0)))?,
        force_weighted: Fabric::of_normals(normals().zip(contacts.iter().map(|c| c.force.f_n.max(0.0))))?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn of_angles(deg: &[f64]) -> Fabric {
        Fabric::of_normals(deg.iter().map(|a| ((a.to_radians().cos(), a.to_radians().sin()), 1.0))).unwrap()
    }

    #[test]
    fn triangular_and_square_networks_are_isotropic() {
        // The 6 directions of a triangular lattice, each contact counted once (3 axes, both ways).
        for f in [of_angles(&[0.0, 60.0, 120.0]), of_angles(&[0.0, 60.0, 120.0, 180.0, 240.0, 300.0])] {
            assert!((f.f_xx - 0.5).abs() < 1e-15 && (f.f_zz - 0.5).abs() < 1e-15 && f.f_xz.abs() < 1e-15, "{f:?}");
            assert!(f.anisotropy < 1e-15);
        }
        let sq = of_angles(&[0.0, 90.0]);
        assert!((sq.f_xx - 0.5).abs() < 1e-15 && (sq.f_zz - 0.5).abs() < 1e-15 && sq.f_xz.abs() < 1e-15);
    }

    #[test]
    fn a_column_is_all_vertical() {
        let f = of_angles(&[90.0, 90.0, -90.0]);
        assert!((f.f_zz - 1.0).abs() < 1e-15 && f.f_xx.abs() < 1e-15);
        assert!((f.anisotropy - 1.0).abs() < 1e-15 && f.angle_deg.abs() < 1e-12);
    }

    #[test]
    fn the_angle_follows_a_tilted_axis() {
        // Normals along a grain moving down and towards +x at 30 degrees from the vertical:
        // n = (sin 30, -cos 30) in simulation axes, i.e. 30 degrees from z towards +x.
        let down_right = Fabric::of_normals([((0.5, -(3f64.sqrt()) / 2.0), 1.0)]).unwrap();
        assert!((down_right.angle_deg - 30.0).abs() < 1e-12, "{down_right:?}");
        let down_left = Fabric::of_normals([((-0.5, -(3f64.sqrt()) / 2.0), 1.0)]).unwrap();
        assert!((down_left.angle_deg + 30.0).abs() < 1e-12);
        // A horizontal axis is at 90 degrees, not -90.
        assert_eq!(of_angles(&[0.0]).angle_deg, 90.0);
        // Half the normals along x, half at 60 degrees: F_xx = (1 + 1/4)/2, F_zz = 3/8, F_xz = -sqrt(3)/8 (n_z = -n_y).
        let f = of_angles(&[0.0, 60.0]);
        assert!((f.f_xx - 0.625).abs() < 1e-15 && (f.f_zz - 0.375).abs() < 1e-15);
        assert!((f.f_xz + 3f64.sqrt() / 8.0).abs() < 1e-15);
        assert!((f.anisotropy - 0.5).abs() < 1e-15, "{f:?}");
        // Major axis 30 degrees above +x (y up): from z (down) towards +x that is 120, i.e. -60 (its other end).
        assert!((f.angle_deg + 60.0).abs() < 1e-12, "{f:?}");
    }

    #[test]
    fn no_contact_no_fabric() {
        assert!(fabric(&[]).is_none());
        assert!(Fabric::of_normals(std::iter::empty()).is_none());
    }
}
