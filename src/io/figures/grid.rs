//! A categorical grid (a heat map of outcomes): labelled rows of labelled cells, each filled
//! with the colour of its class and printed with a short text. The stability matrix draws
//! its cells with it. Nothing here decides a class: the caller hands them over.

use crate::io::figures::render::{Figure, empty, write_both};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// One cell: its text (e.g. the varied value) and its class, an index into the legend.
#[derive(Clone, Debug)]
pub struct GridCell {
    /// Printed in the cell (short: a value and a count).
    pub text: String,
    /// Index of the cell's class in the legend.
    pub class: usize,
}

/// One row of cells with its label.
#[derive(Clone, Debug)]
pub struct GridRow {
    /// Printed left of the row.
    pub label: String,
    /// The row's cells, left to right.
    pub cells: Vec<GridCell>,
}

/// Pixel sizes: label column, cell width and height, title and legend bands.
const LABEL_PX: u32 = 190;
const CELL_W_PX: u32 = 118;
const CELL_H_PX: u32 = 44;
const BAND_PX: u32 = 40;

/// Colours of the classes, in legend order (cycled beyond).
const COLOURS: [RGBColor; 5] = [
    RGBColor(120, 200, 120),
    RGBColor(240, 200, 90),
    RGBColor(220, 90, 80),
    RGBColor(170, 170, 170),
    RGBColor(120, 160, 220),
];

struct Grid<'a> {
    title: &'a str,
    rows: &'a [GridRow],
    legend: &'a [&'a str],
}

impl Figure for Grid<'_> {
    fn size(&self) -> (u32, u32) {
        let cols = self.rows.iter().map(|r| r.cells.len()).max().unwrap_or(1) as u32;
        // At least as wide as the title and the legend.
        let text = (8 * self.title.len()).max(self.legend.iter().map(|l| 30 + 8 * l.len()).sum::<usize>()) as u32;
        ((LABEL_PX + cols * CELL_W_PX + 20).max(text + 20), 2 * BAND_PX + self.rows.len() as u32 * CELL_H_PX + 10)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
        root.fill(&WHITE).map_err(e)?;
        let font = ("sans-serif", 15).into_font();
        root.draw(&Text::new(self.title.to_string(), (10, 12), font.clone())).map_err(e)?;
        for (k, row) in self.rows.iter().enumerate() {
            let y = (BAND_PX + k as u32 * CELL_H_PX) as i32;
            root.draw(&Text::new(row.label.clone(), (8, y + 14), font.clone())).map_err(e)?;
            for (j, cell) in row.cells.iter().enumerate() {
                let x = (LABEL_PX + j as u32 * CELL_W_PX) as i32;
                let colour = COLOURS[cell.class % COLOURS.len()];
                let corners = [(x, y), (x + CELL_W_PX as i32 - 2, y + CELL_H_PX as i32 - 2)];
                root.draw(&Rectangle::new(corners, colour.filled())).map_err(e)?;
                for (m, line) in cell.text.lines().take(2).enumerate() {
                    root.draw(&Text::new(line.to_string(), (x + 5, y + 5 + 18 * m as i32), font.clone())).map_err(e)?;
                }
            }
        }
        let y = (BAND_PX + self.rows.len() as u32 * CELL_H_PX + 6) as i32;
        let mut x = 10;
        for (k, name) in self.legend.iter().enumerate() {
            root.draw(&Rectangle::new([(x, y), (x + 14, y + 14)], COLOURS[k % COLOURS.len()].filled())).map_err(e)?;
            root.draw(&Text::new(name.to_string(), (x + 20, y), font.clone())).map_err(e)?;
            x += 30 + 8 * name.len() as i32;
        }
        Ok(())
    }
}

/// Writes `<stem>.svg` and `<stem>.png`: `rows` of coloured cells under `title`, with the
/// class names `legend` below.
pub fn outcome_grid(
    stem: &Path,
    title: &str,
    rows: &[GridRow],
    legend: &[&str],
) -> Result<[PathBuf; 2], super::FigureError> {
    if rows.iter().all(|r| r.cells.is_empty()) {
        return Err(empty(stem, "no cells".into()));
    }
    write_both(stem, &Grid { title, rows, legend })
}
