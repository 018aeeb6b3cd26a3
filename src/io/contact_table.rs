//! The contact table `contacts.csv` (SPEC section 9): `i,j,xc,yc,nx,ny,fn,ft,sliding` with
//! the tags of the two grains, the contact point, the unit normal from j to i, the normal
//! force (compression positive) and the tangential force on i along `t = (-n_y, n_x)`.
//! Owns the file format only: the contacts and their forces are the engine's.

use crate::engine::Contact;
use crate::engine::Grains;
use crate::io::table::{Column, Row, col, flag, read_flag, round_trip, to_csv};
use serde::{Deserialize, Serialize};

/// One line of `contacts.csv`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the columns are documented in `Row::COLUMNS`
pub struct ContactLine {
    pub i: u32,
    pub j: u32,
    #[serde(serialize_with = "round_trip")]
    pub xc: f64,
    #[serde(serialize_with = "round_trip")]
    pub yc: f64,
    #[serde(serialize_with = "round_trip")]
    pub nx: f64,
    #[serde(serialize_with = "round_trip")]
    pub ny: f64,
    #[serde(rename = "fn", serialize_with = "round_trip")]
    pub f_n: f64,
    #[serde(serialize_with = "round_trip")]
    pub ft: f64,
    #[serde(serialize_with = "flag", deserialize_with = "read_flag")]
    pub sliding: bool,
}

impl Row for ContactLine {
    const FILE: &'static str = "contacts.csv";
    const COLUMNS: &'static [Column] = &[
        col("i", "-", "tag of one grain of the pair"),
        col("j", "-", "tag of the other grain (lines sorted by i, then j)"),
        col("xc", "L", "contact point, x (the middle of the overlap, wrapped into [0, W))"),
        col("yc", "L", "contact point, y"),
        col("nx", "1", "unit normal from j to i, x"),
        col("ny", "1", "unit normal from j to i, y"),
        col("fn", "F", "normal force, compression positive (kn delta + damping, >= 0)"),
        col("ft", "F", "tangential force on i along t = (-ny, nx)"),
        col("sliding", "-", "1 when the contact is at the Coulomb limit, abs(ft) = mu fn, else 0"),
    ];
}

/// The contact table of `contacts` (rows of `g`), sorted by the pair of tags.
pub fn contact_table_string(g: &Grains, contacts: &[Contact]) -> String {
    let mut rows: Vec<ContactLine> = contacts
        .iter()
        .map(|c| {
            let f = &c.force;
            let (i, j) = (g.tag[c.i], g.tag[c.j]);
            ContactLine { i, j, xc: c.xc, yc: c.yc, nx: f.nx, ny: f.ny, f_n: f.f_n, ft: f.ft, sliding: f.sliding }
        })
        .collect();
    rows.sort_by_key(|r| (r.i, r.j));
    to_csv(&rows)
}
