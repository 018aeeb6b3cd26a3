//! Figures as files: every figure is an SVG and a PNG of the same pixel size, written
//! atomically; this module owns the shared rendering and the errors, [`network`] the grain and
//! contact-network pictures (paper Fig. 2), [`profile`] the profile curves (paper Fig. 3, 4),
//! [`history`] values over a sequence of commits (the benchmark history).
//! Nothing here computes physics: the callers hand over grains, segments and curves.
//!
//! Every figure is rendered to temporaries unique to the process (`.<name>.<random>.tmp.svg`,
//! `.tmp.png`) first and renamed to
//! `<stem>.svg` / `<stem>.png` only when both renders succeeded, so a reader never sees a
//! half-written file. The stem's own extension, if any, is kept (`fig.n400` gives
//! `fig.n400.svg`).
//!
//! Inputs are validated before anything is drawn: NaN or infinite coordinates, values or error
//! bars, mismatched lengths, non-positive radii or widths and empty inputs give a
//! [`FigureError`], never a panic. As a last line of defence, a panic inside plotters is caught
//! and reported as [`FigureError::Render`].

pub mod grid;
pub mod history;
pub mod network;
pub mod profile;
pub mod render;

pub use network::{
    NETWORK_MAX_HEIGHT_PX, NETWORK_MIN_HEIGHT_PX, NETWORK_WIDTH_PX, NetworkUnits, Segment, force_network,
    layer_network, network_size, response_network, response_network_of,
};
pub use profile::{Axes, Curve, PROFILE_SIZE_PX, ensemble_profiles, profiles, profiles_on, unicode_name};

pub use render::FigureError;
