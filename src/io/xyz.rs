//! Extended XYZ (the format of OVITO and ASE) of a [`Frame`]'s grains: one file per frame,
//!
//! ```text
//! <number of grains>
//! Lattice="W 0 0 0 H 0 0 0 1" Origin="0 y0 -0.5" pbc="T F F" Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3:omega:R:3:fixed:I:1:contacts:I:1:id:I:1 Time=t Timestep=n
//! M x y 0 r vx vy 0 0 0 omega fixed contacts tag
//! ```
//!
//! `species` is `M` for a mobile grain and `F` for a fixed one (OVITO's particle types);
//! `pos`, `radius`, `velo`, `omega`, `id` are the names OVITO maps to its Position, Radius,
//! Velocity, Angular Velocity (a vector: the disks spin about z, so `(0, 0, omega)`) and
//! Particle Identifier. The cell is the periodic width `W` by the grains' height range from
//! `y0 = min(y - r)` (with a unit thickness in z), periodic in x only. Grains are listed in
//! tag order with round-trip floats. Contacts are not in this format (the `.vtp` files have
//! them). Owns the file format only.

use crate::io::frame::{Frame, FrameGrain};
use std::fmt::Write as _;

/// The `Properties` declaration of every grain line.
pub const XYZ_PROPERTIES: &str = "species:S:1:pos:R:3:radius:R:1:velo:R:3:omega:R:3:fixed:I:1:contacts:I:1:id:I:1";

/// The extended-XYZ text of `frame`.
pub fn xyz_string(frame: &Frame) -> String {
    let (lo, hi) = frame.height_range();
    let height = (hi - lo).max(f64::MIN_POSITIVE);
    let mut s = String::with_capacity(160 * (frame.grains.len() + 2));
    let _ = writeln!(s, "{}", frame.grains.len());
    let _ = writeln!(
        s,
        "Lattice=\"{:?} 0 0 0 {height:?} 0 0 0 1\" Origin=\"0 {lo:?} -0.5\" pbc=\"T F F\" Properties={XYZ_PROPERTIES} Time={:?} Timestep={}",
        frame.width, frame.time, frame.step
    );
    for FrameGrain { record: g, contacts } in &frame.grains {
        let _ = writeln!(
            s,
            "{} {:?} {:?} 0 {:?} {:?} {:?} 0 0 0 {:?} {} {} {}",
            if g.fixed { 'F' } else { 'M' },
            g.x,
            g.y,
            g.r,
            g.vx,
            g.vy,
            g.omega,
            g.fixed as u8,
            contacts,
            g.tag
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::GrainRecord;

    #[test]
    fn header_and_lines_follow_the_declared_properties() {
        let record = GrainRecord { tag: 7, x: 1.5, y: 2.0, r: 0.5, vx: 0.1, vy: 0.2, omega: -1.0, fixed: true };
        let g = FrameGrain { record, contacts: 3 };
        let f = Frame { step: 40, time: 0.5, width: 8.0, grains: vec![g], contacts: vec![] };
        let text = xyz_string(&f);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "1");
        assert!(lines[1].starts_with("Lattice=\"8.0 0 0 0 1.0 0 0 0 1\" Origin=\"0 1.5 -0.5\" pbc=\"T F F\""));
        assert!(lines[1].ends_with("Time=0.5 Timestep=40"));
        assert_eq!(lines[2], "F 1.5 2.0 0 0.5 0.1 0.2 0 0 0 -1.0 1 3 7");
        // Columns: species 1 + pos 3 + radius 1 + velo 3 + omega 3, fixed, contacts, id.
        let declared: usize = XYZ_PROPERTIES.split(':').skip(2).step_by(3).map(|n| n.parse::<usize>().unwrap()).sum();
        assert_eq!(lines[2].split(' ').count(), declared);
    }
}
