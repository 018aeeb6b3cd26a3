//! The contact forces of a state as one vector, in the column layout the sparse probe and
//! coarse-graining operators act on.

use crate::engine::Contact;

/// The force vector of every contact, `[F_x, F_y]` of the force on grain `i`, as the
/// operator's columns expect.
pub fn force_columns(contacts: &[Contact]) -> Vec<f64> {
    contacts
        .iter()
        .flat_map(|c| {
            let (fx, fy) = c.force.on_i();
            [fx, fy]
        })
        .collect()
}
