//! The contact table `contacts.csv` (SPEC section 9): `i,j,xc,yc,nx,ny,fn,ft,sliding` with
//! the tags of the two grains, the contact point, the unit normal from j to i, the normal
//! force (compression positive) and the tangential force on i along `t = (-n_y, n_x)`.
//! Owns the file format only: the contacts and their forces are the engine's.

use crate::engine::Contact;
use crate::engine::Grains;
use std::fmt::Write as _;

/// Header of the contact table.
pub const CONTACT_HEADER: &str = "i,j,xc,yc,nx,ny,fn,ft,sliding";

/// The contact table of `contacts` (rows of `g`), sorted by the pair of tags.
pub fn contact_table_string(g: &Grains, contacts: &[Contact]) -> String {
    let mut rows: Vec<(u32, u32, &Contact)> = contacts.iter().map(|c| (g.tag[c.i], g.tag[c.j], c)).collect();
    rows.sort_by_key(|&(a, b, _)| (a, b));
    let mut s = String::with_capacity(64 * (rows.len() + 1));
    s.push_str(CONTACT_HEADER);
    s.push('\n');
    for (a, b, c) in rows {
        let f = &c.force;
        let _ = writeln!(
            s,
            "{a},{b},{:?},{:?},{:?},{:?},{:?},{:?},{}",
            c.xc, c.yc, f.nx, f.ny, f.f_n, f.ft, f.sliding as u8
        );
    }
    s
}
