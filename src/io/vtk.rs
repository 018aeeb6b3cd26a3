//! VTK XML PolyData (`.vtp`, ASCII) files of a [`Frame`] and the `.pvd` collection that
//! ParaView opens as one time series.
//!
//! Each frame is two files, so that each holds exactly one table: the grains
//! ([`grains_vtp`]: one point per grain at its centre, `z = 0`, no cells; point data `tag`,
//! `radius`, `velocity` (3 components, `v_z = 0`), `omega`, `fixed` (0/1), `contacts`) and the
//! contacts ([`contacts_vtp`]: one line cell per contact from the centre of grain `i` to the
//! centre of grain `j`, unwrapped across the periodic seam, so two points per contact; cell
//! data `i`, `j`, `fn`, `ft`, `sliding` (0/1) and, for response runs, `dfn`, the change of
//! `fn` against the unloaded reference). The `.pvd` ([`collection_pvd`]) lists both files of
//! every frame as parts 0 (grains) and 1 (contacts) of one time step.
//!
//! Floats are written with the shortest round-trip formatting, so a reader gets the bits of
//! `grains.csv` and `contacts.csv` back. Owns the file format only.

use crate::engine::GrainRecord;
use crate::io::frame::Frame;
use std::fmt::Write as _;

/// Appends one `DataArray` of `values` (already formatted, space separated).
fn data_array(s: &mut String, ty: &str, name: &str, components: usize, values: impl Iterator<Item = String>) {
    let _ = write!(s, "        <DataArray type=\"{ty}\" Name=\"{name}\"");
    if components > 1 {
        let _ = write!(s, " NumberOfComponents=\"{components}\"");
    }
    s.push_str(" format=\"ascii\">\n         ");
    for (k, v) in values.enumerate() {
        // Lines of a few numbers keep the file readable and the lines short.
        if k > 0 {
            s.push_str(if k % (6 * components) == 0 { "\n         " } else { " " });
        }
        s.push_str(&v);
    }
    s.push_str("\n        </DataArray>\n");
}

/// The XML prologue and the opening of a one-piece PolyData.
fn open_piece(s: &mut String, points: usize, lines: usize) {
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
    s.push_str("  <PolyData>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{points}\" NumberOfVerts=\"0\" NumberOfLines=\"{lines}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
}

/// Closes what [`open_piece`] opened.
fn close_piece(s: &mut String) {
    s.push_str("    </Piece>\n  </PolyData>\n</VTKFile>\n");
}

/// `Points`: the coordinates `(x, y, 0)`.
fn points(s: &mut String, xy: impl Iterator<Item = (f64, f64)>) {
    s.push_str("      <Points>\n");
    data_array(s, "Float64", "Points", 3, xy.flat_map(|(x, y)| [format!("{x:?}"), format!("{y:?}"), "0".into()]));
    s.push_str("      </Points>\n");
}

/// The grains of `frame` as a `.vtp`: points with point data (see the module doc).
pub fn grains_vtp(frame: &Frame) -> String {
    let g: Vec<&GrainRecord> = frame.grains.iter().map(|g| &g.record).collect();
    let mut s = String::with_capacity(200 * (g.len() + 4));
    open_piece(&mut s, g.len(), 0);
    s.push_str("      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
    data_array(&mut s, "Int64", "tag", 1, g.iter().map(|g| g.tag.to_string()));
    data_array(&mut s, "Float64", "radius", 1, g.iter().map(|g| format!("{:?}", g.r)));
    let v = g.iter().flat_map(|g| [format!("{:?}", g.vx), format!("{:?}", g.vy), "0".into()]);
    data_array(&mut s, "Float64", "velocity", 3, v);
    data_array(&mut s, "Float64", "omega", 1, g.iter().map(|g| format!("{:?}", g.omega)));
    data_array(&mut s, "UInt8", "fixed", 1, g.iter().map(|g| (g.fixed as u8).to_string()));
    data_array(&mut s, "Int32", "contacts", 1, frame.grains.iter().map(|g| g.contacts.to_string()));
    s.push_str("      </PointData>\n");
    points(&mut s, g.iter().map(|g| (g.x, g.y)));
    close_piece(&mut s);
    s
}

/// The contacts of `frame` as a `.vtp`: one line per contact with cell data (module doc).
pub fn contacts_vtp(frame: &Frame) -> String {
    let c = &frame.contacts;
    let mut s = String::with_capacity(160 * (c.len() + 4));
    open_piece(&mut s, 2 * c.len(), c.len());
    let response = c.iter().all(|c| c.delta_f_n.is_some()) && !c.is_empty();
    s.push_str(if response { "      <CellData Scalars=\"dfn\">\n" } else { "      <CellData Scalars=\"fn\">\n" });
    data_array(&mut s, "Int64", "i", 1, c.iter().map(|c| c.i.to_string()));
    data_array(&mut s, "Int64", "j", 1, c.iter().map(|c| c.j.to_string()));
    data_array(&mut s, "Float64", "fn", 1, c.iter().map(|c| format!("{:?}", c.f_n)));
    data_array(&mut s, "Float64", "ft", 1, c.iter().map(|c| format!("{:?}", c.f_t)));
    data_array(&mut s, "UInt8", "sliding", 1, c.iter().map(|c| (c.sliding as u8).to_string()));
    if response {
        data_array(&mut s, "Float64", "dfn", 1, c.iter().map(|c| format!("{:?}", c.delta_f_n.unwrap_or(0.0))));
    }
    s.push_str("      </CellData>\n");
    points(&mut s, c.iter().flat_map(|c| [c.from, c.to]));
    s.push_str("      <Lines>\n");
    data_array(&mut s, "Int64", "connectivity", 1, (0..2 * c.len()).map(|k| k.to_string()));
    data_array(&mut s, "Int64", "offsets", 1, (1..=c.len()).map(|k| (2 * k).to_string()));
    s.push_str("      </Lines>\n");
    close_piece(&mut s);
    s
}

/// One time step of a `.pvd` collection: its time and the file names (relative to the
/// collection) of its grains and contacts.
#[derive(Clone, Debug, PartialEq)]
pub struct CollectionEntry {
    /// Time of the frame.
    pub time: f64,
    /// The grains file (part 0).
    pub grains: String,
    /// The contacts file (part 1).
    pub contacts: String,
}

/// The `.pvd` collection of `entries`, in the order given (ParaView expects increasing time).
pub fn collection_pvd(entries: &[CollectionEntry]) -> String {
    let mut s = String::with_capacity(120 * (entries.len() + 4));
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    s.push_str("  <Collection>\n");
    for e in entries {
        for (part, file) in [(0, &e.grains), (1, &e.contacts)] {
            let _ = writeln!(s, "    <DataSet timestep=\"{:?}\" group=\"\" part=\"{part}\" file=\"{file}\"/>", e.time);
        }
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::frame::{FrameContact, FrameGrain};

    fn frame(response: bool) -> Frame {
        let grain = |tag, x: f64, fixed| FrameGrain {
            record: GrainRecord { tag, x, y: 0.5, r: 0.4, vx: 0.1, vy: -0.2, omega: 3.0, fixed },
            contacts: 1,
        };
        Frame {
            step: 10,
            time: 0.25,
            width: 4.0,
            grains: vec![grain(0, 0.1, false), grain(1, 3.9, true)],
            contacts: vec![FrameContact {
                i: 0,
                j: 1,
                from: (0.1, 0.5),
                to: (-0.1, 0.5),
                f_n: 2.5,
                f_t: -0.125,
                sliding: true,
                delta_f_n: response.then_some(0.5),
            }],
        }
    }

    /// The text between `<DataArray ... Name="name" ...>` and its closing tag, split.
    fn array(xml: &str, name: &str) -> Vec<String> {
        let start = xml.find(&format!("Name=\"{name}\"")).unwrap_or_else(|| panic!("no array {name}"));
        let body = &xml[start..];
        let open = body.find('>').unwrap() + 1;
        let close = body.find("</DataArray>").unwrap();
        body[open..close].split_whitespace().map(String::from).collect()
    }

    #[test]
    fn grains_file_holds_every_column() {
        let xml = grains_vtp(&frame(false));
        assert!(xml.contains("NumberOfPoints=\"2\""));
        assert_eq!(array(&xml, "tag"), ["0", "1"]);
        assert_eq!(array(&xml, "radius"), ["0.4", "0.4"]);
        assert_eq!(array(&xml, "velocity"), ["0.1", "-0.2", "0", "0.1", "-0.2", "0"]);
        assert_eq!(array(&xml, "fixed"), ["0", "1"]);
        assert_eq!(array(&xml, "Points"), ["0.1", "0.5", "0", "3.9", "0.5", "0"]);
    }

    #[test]
    fn contacts_are_lines_across_the_seam_with_cell_data() {
        let xml = contacts_vtp(&frame(false));
        assert!(xml.contains("NumberOfPoints=\"2\"") && xml.contains("NumberOfLines=\"1\""));
        assert_eq!(array(&xml, "Points"), ["0.1", "0.5", "0", "-0.1", "0.5", "0"]);
        assert_eq!(array(&xml, "connectivity"), ["0", "1"]);
        assert_eq!(array(&xml, "offsets"), ["2"]);
        assert_eq!(array(&xml, "ft"), ["-0.125"]);
        assert_eq!(array(&xml, "sliding"), ["1"]);
        assert!(!xml.contains("\"dfn\""));
        assert_eq!(array(&contacts_vtp(&frame(true)), "dfn"), ["0.5"]);
    }

    #[test]
    fn collection_lists_both_parts_of_every_step() {
        let e = |t: f64, k| CollectionEntry { time: t, grains: format!("g{k}.vtp"), contacts: format!("c{k}.vtp") };
        let pvd = collection_pvd(&[e(0.0, 0), e(0.5, 1)]);
        assert_eq!(pvd.matches("<DataSet").count(), 4);
        assert!(pvd.contains("timestep=\"0.5\" group=\"\" part=\"1\" file=\"c1.vtp\""));
    }
}
