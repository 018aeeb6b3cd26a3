//! stub
pub struct Fit;
pub enum MediumKind { Isotropic }
pub fn fit() {}
