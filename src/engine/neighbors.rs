//! Cell binning and the half Verlet neighbour list in CSR form, with a skin.
//!
//! A pair `(i, j)`, `i < j` in storage rows, is listed when `|x_i - x_j| < r_i + r_j + skin`
//! (minimum image in x). The list stays valid until some grain has moved more than
//! `skin / 2` since the build, so the rebuild test is `max |x - x_build| > skin / 2`.
//! Pairs of two fixed grains are never listed: they exert no force that matters.
//! A build bins the rows into cells, searches the pairs of each half of the rows (on one
//! thread or two: [`SEARCH_PARTS`]), and joins the halves. The fill cursors live in a
//! `bumpalo` arena reset each build; the cell contents and the parts' output are kept and
//! reused, so a build allocates nothing once grown.

use crate::engine::grains::{Grains, morton_key};
use bumpalo::Bump;

/// Half neighbour list: the partners of row `i` are `partner[offsets[i]..offsets[i+1]]`,
/// all greater than `i`, ascending. A pair's index in `partner` is its **slot**.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    /// Row starts, `len = n + 1`.
    pub offsets: Vec<u32>,
    /// Partner row of each slot.
    pub partner: Vec<u32>,
    /// Row `i` of each slot (the CSR offsets expanded), so that SIMD lanes can take any
    /// run of consecutive slots across rows.
    pub rows: Vec<u32>,
    /// Number of builds so far.
    pub builds: u64,
    /// Scratch of a build, kept so that a rebuild allocates nothing once grown: the binning
    /// (read by every search part) and each part's own output.
    pub(crate) bins: Binning,
    pub(crate) parts: [SearchPart; SEARCH_PARTS],
}

impl PartialEq for NeighborList {
    /// Two lists are equal when they list the same pairs (scratch aside).
    fn eq(&self, o: &NeighborList) -> bool {
        self.offsets == o.offsets && self.partner == o.partner && self.builds == o.builds
    }
}

/// Most neighbour cells per grain a binning makes (rows of cells merge beyond it).
const MAX_CELLS_PER_GRAIN: usize = 4;

/// Parts of the pair search of a build: halves of the rows.
pub const SEARCH_PARTS: usize = 2;

/// The cells of one build: rows sorted by cell (`items[start[c]..start[c+1]]` in cell `c`).
#[derive(Clone, Debug, Default)]
pub struct Binning {
    grid: CellGrid,
    width: f64,
    skin: f64,
    cell_of_row: Vec<u32>,
    start: Vec<u32>,
    items: Vec<u32>,
}

/// What one search part found: the partners of its rows, and where each row's run ends.
#[derive(Clone, Debug, Default)]
pub struct SearchPart {
    partners: Vec<u32>,
    ends: Vec<u32>,
    /// Scratch of one row.
    row: Vec<u32>,
}

impl Binning {
    /// Rows of part `p`.
    pub fn part_rows(&self, p: usize) -> std::ops::Range<usize> {
        let n = self.cell_of_row.len();
        (n * p / SEARCH_PARTS)..(n * (p + 1) / SEARCH_PARTS)
    }

    /// Searches the partners of the rows of part `p` in the 3 x 3 cells around each:
    /// `j > i`, not both fixed, `|x_i - x_j| < r_i + r_j + skin`, ascending.
    pub fn search(&self, g: &Grains, p: usize, out: &mut SearchPart) {
        let grid = self.grid;
        out.partners.clear();
        out.ends.clear();
        let ncols = match grid.nx {
            1 => 1,
            2 => 2,
            _ => 3,
        };
        for i in self.part_rows(p) {
            let c = self.cell_of_row[i];
            let (cx, cy) = (c % grid.nx, c / grid.nx);
            // Distinct periodic x-neighbours of a column (fewer than 3 when nx < 3).
            let mut cols = [cx, (cx + 1) % grid.nx, (cx + grid.nx - 1) % grid.nx];
            cols[..ncols].sort_unstable();
            out.row.clear();
            let fixed_i = g.is_fixed(i);
            for ry in cy.saturating_sub(1)..=(cy + 1).min(grid.ny - 1) {
                for &rx in &cols[..ncols] {
                    let cell = (ry * grid.nx + rx) as usize;
                    for &j in &self.items[self.start[cell] as usize..self.start[cell + 1] as usize] {
                        let ju = j as usize;
                        if ju <= i || (fixed_i && g.is_fixed(ju)) {
                            continue;
                        }
                        let dx = wrap_delta(g.x[i] - g.x[ju], self.width);
                        let dy = g.y[i] - g.y[ju];
                        let cut = g.r[i] + g.r[ju] + self.skin;
                        if dx * dx + dy * dy < cut * cut {
                            out.row.push(j);
                        }
                    }
                }
            }
            out.row.sort_unstable();
            out.partners.extend_from_slice(&out.row);
            out.ends.push(out.partners.len() as u32);
        }
    }
}

/// The cell grid of one build: `nx` periodic columns of width `W / nx`, `ny` rows of height
/// `cell` starting at `y0`.
#[derive(Clone, Copy, Debug, Default)]
pub struct CellGrid {
    /// Number of periodic cell columns across the width `W`.
    pub nx: u32,
    /// Number of cell rows covering the grains' heights.
    pub ny: u32,
    /// Cell width `W / nx` (length units).
    pub cell_w: f64,
    /// Cell height, no smaller than the largest pair cutoff (length units).
    pub cell_h: f64,
    /// Bottom of the lowest cell row: the lowest grain centre (length units, `y` up).
    pub y0: f64,
}

impl CellGrid {
    /// Cells no smaller than `min_cell` (the largest pair cutoff), covering all grains.
    pub fn covering(g: &Grains, width: f64, min_cell: f64) -> CellGrid {
        let nx = ((width / min_cell).floor() as u32).max(1);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &y in &g.y {
            lo = lo.min(y);
            hi = hi.max(y);
        }
        if !lo.is_finite() {
            lo = 0.0;
            hi = 0.0;
        }
        // At most a few cells per grain: a layer blown apart (grains thrown far up) would
        // otherwise ask for more cells than memory holds, and binning would take minutes.
        // Taller cells stay correct (every pair within the cutoff is still in adjacent cells).
        let max_rows = ((MAX_CELLS_PER_GRAIN * g.len().max(1)) as u64 / nx as u64).clamp(1, 1 << 20) as u32;
        let span = hi - lo;
        let wanted = ((span / min_cell).floor() as u64).saturating_add(1);
        let ny = wanted.min(max_rows as u64) as u32;
        let cell_h = if (ny as u64) < wanted { (span / ny as f64).max(min_cell) * (1.0 + 1e-12) } else { min_cell };
        CellGrid { nx, ny, cell_w: width / nx as f64, cell_h, y0: lo }
    }

    /// Cell coordinates of a point.
    #[inline]
    pub fn cell_of(&self, x: f64, y: f64) -> (u32, u32) {
        let cx = ((x / self.cell_w) as i64).clamp(0, self.nx as i64 - 1) as u32;
        let cy = (((y - self.y0) / self.cell_h) as i64).clamp(0, self.ny as i64 - 1) as u32;
        (cx, cy)
    }

    /// Morton keys of every grain's cell, written into `keys` (one per row).
    pub fn morton_keys(&self, g: &Grains, keys: &mut [u64]) {
        for ((k, &x), &y) in keys.iter_mut().zip(&g.x).zip(&g.y) {
            let (cx, cy) = self.cell_of(x, y);
            *k = morton_key(cx, cy);
        }
    }
}

/// Minimum-image difference `a - b` on a periodic axis of length `w`.
#[inline(always)]
pub fn wrap_delta(d: f64, w: f64) -> f64 {
    if d > 0.5 * w {
        d - w
    } else if d < -0.5 * w {
        d + w
    } else {
        d
    }
}

impl NeighborList {
    /// A list from its CSR parts (a checkpoint), with the slot rows expanded.
    pub fn from_csr(offsets: Vec<u32>, partner: Vec<u32>, builds: u64) -> NeighborList {
        let mut nl = NeighborList { offsets, partner, builds, ..NeighborList::default() };
        nl.expand_rows();
        nl
    }

    /// Fills `rows` from `offsets`.
    fn expand_rows(&mut self) {
        self.rows.clear();
        for (i, w) in self.offsets.windows(2).enumerate() {
            self.rows.extend(std::iter::repeat_n(i as u32, (w[1] - w[0]) as usize));
        }
    }

    /// Number of listed pairs.
    pub fn len(&self) -> usize {
        self.partner.len()
    }

    /// True when no pair is listed.
    pub fn is_empty(&self) -> bool {
        self.partner.is_empty()
    }

    /// Heap bytes held by the list (row starts and partners, from their capacities).
    pub fn memory_bytes(&self) -> usize {
        (self.offsets.capacity() + self.partner.capacity()) * size_of::<u32>()
    }

    /// Rebuilds the list from the current positions and records them as `x_build, y_build`
    /// (on one thread: [`NeighborList::bin`], both [`SEARCH_PARTS`], [`NeighborList::assemble`]).
    pub fn build(&mut self, g: &mut Grains, width: f64, skin: f64, arena: &mut Bump) {
        self.bin(g, width, skin, arena);
        self.search_all(g);
        self.assemble(g);
    }

    /// Middle stage of a build on one thread: every search part in turn (parts running on
    /// two threads call [`Binning::search`] themselves).
    pub fn search_all(&mut self, g: &Grains) {
        for (p, part) in self.parts.iter_mut().enumerate() {
            self.bins.search(g, p, part);
        }
    }

    /// First stage of a build: bins the rows into cells (counting sort; the fill cursors in
    /// the arena).
    pub fn bin(&mut self, g: &Grains, width: f64, skin: f64, arena: &mut Bump) {
        arena.reset();
        let n = g.len();
        let r_max = g.r.iter().cloned().fold(0.0, f64::max);
        let grid = CellGrid::covering(g, width, 2.0 * r_max + skin);
        let ncell = (grid.nx * grid.ny) as usize;
        let b = &mut self.bins;
        b.grid = grid;
        b.width = width;
        b.skin = skin;
        b.cell_of_row.clear();
        b.cell_of_row.resize(n, 0);
        b.start.clear();
        b.start.resize(ncell + 1, 0);
        for ((cell, &x), &y) in b.cell_of_row.iter_mut().zip(&g.x).zip(&g.y) {
            let (cx, cy) = grid.cell_of(x, y);
            *cell = cy * grid.nx + cx;
            b.start[*cell as usize + 1] += 1;
        }
        for c in 0..ncell {
            b.start[c + 1] += b.start[c];
        }
        let fill = arena.alloc_slice_copy(&b.start[..ncell]);
        b.items.clear();
        b.items.resize(n, 0);
        for (k, &c) in b.cell_of_row.iter().enumerate() {
            b.items[fill[c as usize] as usize] = k as u32;
            fill[c as usize] += 1;
        }
    }

    /// Last stage of a build: joins the parts' rows into the CSR list, expands the slot
    /// rows, and records the positions as `x_build, y_build`.
    pub fn assemble(&mut self, g: &mut Grains) {
        self.offsets.clear();
        self.partner.clear();
        self.offsets.push(0);
        for part in &self.parts {
            let base = self.partner.len() as u32;
            self.offsets.extend(part.ends.iter().map(|&e| base + e));
            self.partner.extend_from_slice(&part.partners);
        }
        self.expand_rows();
        g.x_build.copy_from_slice(&g.x);
        g.y_build.copy_from_slice(&g.y);
        self.builds += 1;
    }

    /// Rows of each slot (`i` of the pair), expanded from the CSR offsets.
    pub fn slot_rows(&self) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        (0..self.offsets.len().saturating_sub(1)).flat_map(move |i| {
            (self.offsets[i] as usize..self.offsets[i + 1] as usize).map(move |s| (s, i, self.partner[s] as usize))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::grains::GrainRecord;

    fn brute_pairs(g: &Grains, w: f64, skin: f64) -> Vec<(u32, u32)> {
        let mut v = Vec::new();
        for i in 0..g.len() {
            for j in i + 1..g.len() {
                if g.is_fixed(i) && g.is_fixed(j) {
                    continue;
                }
                let dx = wrap_delta(g.x[i] - g.x[j], w);
                let dy = g.y[i] - g.y[j];
                let c = g.r[i] + g.r[j] + skin;
                if dx * dx + dy * dy < c * c {
                    v.push((i as u32, j as u32));
                }
            }
        }
        v
    }

    #[test]
    fn cell_list_equals_brute_force_with_periodic_x() {
        // A pseudo-random cloud (LCG, no dependency on the code under test).
        let mut s = 12345u64;
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for &w in &[3.0, 5.5, 20.0] {
            let recs: Vec<GrainRecord> = (0..300)
                .map(|k| GrainRecord {
                    tag: k,
                    x: next() * w,
                    y: next() * 15.0,
                    r: 1.0 / 3.0 + next() / 3.0,
                    vx: 0.0,
                    vy: 0.0,
                    omega: 0.0,
                    fixed: k % 17 == 0,
                })
                .collect();
            let mut g = Grains::from_records(&recs, 1.0);
            let mut nl = NeighborList::default();
            let mut arena = Bump::new();
            nl.build(&mut g, w, 0.1, &mut arena);
            let got: Vec<(u32, u32)> = nl.slot_rows().map(|(_, i, j)| (i as u32, j as u32)).collect();
            assert_eq!(got, brute_pairs(&g, w, 0.1), "width {w}");
        }
    }
}
