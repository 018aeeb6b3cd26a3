//! The shared rendering of every figure: SVG and PNG of one pixel size written atomically
//! (temporary names, then renamed), the input checks' errors, and a panic inside plotters
//! caught as [`FigureError::Render`].

use crate::io::atomic::{persist, temporary_beside};
use std::ffi::OsString;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

/// Why a figure could not be written. Every message is one line naming the figure's files.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// Nothing to plot (no grains, no curves, a curve without points).
    #[error("figure {}.svg/.png: nothing to plot: {what}", .stem.display())]
    Empty {
        /// The figure's stem as given.
        stem: PathBuf,
        /// What is missing.
        what: String,
    },
    /// A coordinate, radius, value, error bar or width is NaN or infinite.
    #[error("figure {}.svg/.png: non-finite input: {what}", .stem.display())]
    NonFinite {
        /// The figure's stem as given.
        stem: PathBuf,
        /// Which number, where.
        what: String,
    },
    /// Inconsistent input: lengths differ, a width or radius is not positive, an error bar is
    /// negative, or the data span is too large to map to pixels.
    #[error("figure {}.svg/.png: invalid input: {what}", .stem.display())]
    Invalid {
        /// The figure's stem as given.
        stem: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// plotters failed to draw or encode the file (or panicked while doing so).
    #[error("cannot render {}: {message}", .path.display())]
    Render {
        /// The temporary file being rendered.
        path: PathBuf,
        /// The backend's message, on one line.
        message: String,
    },
    /// Creating the temporary file beside the figure, or renaming it into place, failed.
    #[error("cannot write {}: {source}", .path.display())]
    Io {
        /// The final file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

// ---------------------------------------------------------------------------------------------
// Rendering to both files, atomically.

/// A figure that knows its pixel size and can draw itself on any plotters backend.
pub(super) trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// `<stem><suffix>`, keeping whatever extension the stem already has.
fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    let mut s: OsString = stem.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Draws `fig` on the backend `backend` makes (an SVG or a PNG file at `tmp`) and presents it;
/// a plotters error or panic becomes a [`FigureError::Render`] naming `tmp`.
fn render<F: Figure, DB: DrawingBackend>(tmp: &Path, fig: &F, backend: impl FnOnce() -> DB) -> Result<(), FigureError> {
    let run = || -> Result<(), String> {
        let root = backend().into_drawing_area();
        fig.draw(&root)?;
        root.present().map_err(|e| e.to_string())
    };
    match catch_unwind(AssertUnwindSafe(run)) {
        Ok(Ok(())) => Ok(()),
        Ok(Err(m)) => Err(FigureError::Render { path: tmp.to_path_buf(), message: one_line(&m) }),
        Err(p) => Err(FigureError::Render {
            path: tmp.to_path_buf(),
            message: format!("plotters panicked: {}", one_line(&panic_message(&*p))),
        }),
    }
}

/// DejaVu Sans (`assets/fonts/DejaVuSans.ttf`, Bitstream Vera licence in
/// `assets/fonts/DejaVuSans-LICENSE.txt`), embedded in the binary: every text of every figure
/// is drawn with it, so the program needs no font library or system font at run time.
static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// The family name every figure's text asks for.
pub(super) const FONT_FAMILY: &str = "sans-serif";

/// Registers [`FONT`] as [`FONT_FAMILY`] with plotters, once per process.
fn register_font() -> Result<(), FigureError> {
    static DONE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *DONE.get_or_init(|| plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(FigureError::Render {
            path: PathBuf::from("DejaVuSans.ttf"),
            message: "the embedded font is invalid".into(),
        })
    }
}

/// Render both to temporaries unique to this process (`.<stem>.svg.<random>.tmp.svg`, and
/// the same for the PNG), then rename both into place; the temporaries are removed on failure.
pub(super) fn write_both<F: Figure>(stem: &Path, fig: &F) -> Result<[PathBuf; 2], FigureError> {
    register_font()?;
    let svg = with_suffix(stem, ".svg");
    let png = with_suffix(stem, ".png");
    // The PNG temporary must end in `.png`: plotters picks the encoder from the extension.
    let io = |path: &PathBuf| {
        let path = path.clone();
        move |source| FigureError::Io { path, source }
    };
    let tmp_svg = temporary_beside(&svg, ".svg").map_err(io(&svg))?;
    let tmp_png = temporary_beside(&png, ".png").map_err(io(&png))?;
    render(tmp_svg.path(), fig, || SVGBackend::new(tmp_svg.path(), fig.size()))?;
    render(tmp_png.path(), fig, || BitMapBackend::new(tmp_png.path(), fig.size()))?;
    persist(tmp_svg, &svg).map_err(io(&svg))?;
    persist(tmp_png, &png).map_err(io(&png))?;
    Ok([svg, png])
}

pub(super) fn nonfinite(stem: &Path, what: String) -> FigureError {
    FigureError::NonFinite { stem: stem.to_path_buf(), what }
}

pub(super) fn invalid(stem: &Path, what: String) -> FigureError {
    FigureError::Invalid { stem: stem.to_path_buf(), what }
}

pub(super) fn empty(stem: &Path, what: String) -> FigureError {
    FigureError::Empty { stem: stem.to_path_buf(), what }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suffix_keeps_stem_extension() {
        assert_eq!(with_suffix(Path::new("a/fig.n400"), ".tmp.png"), PathBuf::from("a/fig.n400.tmp.png"));
    }
}
