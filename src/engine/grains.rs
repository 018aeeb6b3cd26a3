//! Structure-of-arrays grain storage, stable tags apart from storage rows, and the one
//! [`Permutation`] through which every per-grain store is re-ordered (Morton order).
//!
//! Coordinates: `x` horizontal in `[0, W)` (periodic), `y` vertical, up. A fixed grain has
//! `inv_mass = inv_inertia = 0`: it never moves and has infinite mass.

/// Permanent identity of a grain, kept through every re-ordering of the storage rows.
pub type Tag = u32;

/// The grain columns. Row `k` of every column describes the same grain, `tag[k]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Grains {
    /// Centre x, wrapped into `[0, W)`.
    pub x: Vec<f64>,
    /// Centre y (up).
    pub y: Vec<f64>,
    /// Velocity x.
    pub vx: Vec<f64>,
    /// Velocity y.
    pub vy: Vec<f64>,
    /// Angular velocity (counter-clockwise positive).
    pub omega: Vec<f64>,
    /// Total force x of the last force evaluation (contacts + gravity + loads).
    pub fx: Vec<f64>,
    /// Total force y of the last force evaluation.
    pub fy: Vec<f64>,
    /// Torque of the last force evaluation.
    pub torque: Vec<f64>,
    /// Radius.
    pub r: Vec<f64>,
    /// `1/m` (0 for a fixed grain).
    pub inv_mass: Vec<f64>,
    /// `1/I`, `I = m r^2 / 2` (0 for a fixed grain).
    pub inv_inertia: Vec<f64>,
    /// External force x (overloads), constant between two changes by the protocol.
    pub ext_fx: Vec<f64>,
    /// External force y (overloads; a downward load is negative).
    pub ext_fy: Vec<f64>,
    /// Centre x at the last neighbour build (for the skin test).
    pub x_build: Vec<f64>,
    /// Centre y at the last neighbour build.
    pub y_build: Vec<f64>,
    /// Permanent identity of the grain in each row.
    pub tag: Vec<Tag>,
    /// Inverse of `tag`: `row_of[tag]` is the storage row of that grain.
    pub row_of: Vec<u32>,
}

/// One grain as read from or written to a grain table (SPEC section 8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GrainRecord {
    /// Permanent identity of the grain.
    pub tag: Tag,
    /// Centre x, in `[0, W)` (length units).
    pub x: f64,
    /// Centre y (up, length units).
    pub y: f64,
    /// Radius (length units).
    pub r: f64,
    /// Velocity x (ignored for a fixed grain).
    pub vx: f64,
    /// Velocity y (ignored for a fixed grain).
    pub vy: f64,
    /// Angular velocity, counter-clockwise positive (ignored for a fixed grain).
    pub omega: f64,
    /// Fixed grain: infinite mass and inertia, never moves.
    pub fixed: bool,
}

impl Grains {
    /// Builds the store from records; tags must be `0..n` in some order (checked by the caller).
    /// Mass `m = density pi r^2`, inertia `m r^2 / 2`; fixed grains get zero inverses.
    pub fn from_records(records: &[GrainRecord], density: f64) -> Grains {
        let n = records.len();
        let mut g = Grains::default();
        let col = |f: &dyn Fn(&GrainRecord) -> f64| records.iter().map(f).collect::<Vec<f64>>();
        g.x = col(&|r| r.x);
        g.y = col(&|r| r.y);
        g.vx = col(&|r| if r.fixed { 0.0 } else { r.vx });
        g.vy = col(&|r| if r.fixed { 0.0 } else { r.vy });
        g.omega = col(&|r| if r.fixed { 0.0 } else { r.omega });
        g.r = col(&|r| r.r);
        g.inv_mass = col(&|r| if r.fixed { 0.0 } else { 1.0 / (density * std::f64::consts::PI * r.r * r.r) });
        g.inv_inertia = col(&|r| {
            if r.fixed { 0.0 } else { 2.0 / (density * std::f64::consts::PI * r.r.powi(4)) }
        });
        g.fx = vec![0.0; n];
        g.fy = vec![0.0; n];
        g.torque = vec![0.0; n];
        g.ext_fx = vec![0.0; n];
        g.ext_fy = vec![0.0; n];
        g.x_build = g.x.clone();
        g.y_build = g.y.clone();
        g.tag = records.iter().map(|r| r.tag).collect();
        g.row_of = vec![0; n];
        for (row, &t) in g.tag.iter().enumerate() {
            g.row_of[t as usize] = row as u32;
        }
        g
    }

    /// Number of grains (mobile and fixed).
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when there are no grains.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Heap bytes held by the columns (from their capacities, so it counts what is
    /// allocated, not only what is in use).
    pub fn memory_bytes(&self) -> usize {
        let f64s = [
            &self.x,
            &self.y,
            &self.vx,
            &self.vy,
            &self.omega,
            &self.fx,
            &self.fy,
            &self.torque,
            &self.r,
            &self.inv_mass,
            &self.inv_inertia,
            &self.ext_fx,
            &self.ext_fy,
            &self.x_build,
            &self.y_build,
        ];
        let f = f64s.iter().map(|c| c.capacity()).sum::<usize>() * size_of::<f64>();
        f + (self.tag.capacity() + self.row_of.capacity()) * size_of::<u32>()
    }

    /// True for a fixed (bottom) grain.
    #[inline]
    pub fn is_fixed(&self, row: usize) -> bool {
        self.inv_mass[row] == 0.0
    }

    /// Mass of a row (infinite for a fixed grain).
    pub fn mass(&self, row: usize) -> f64 {
        1.0 / self.inv_mass[row]
    }

    /// The grain of a row as a record.
    pub fn record(&self, row: usize) -> GrainRecord {
        GrainRecord {
            tag: self.tag[row],
            x: self.x[row],
            y: self.y[row],
            r: self.r[row],
            vx: self.vx[row],
            vy: self.vy[row],
            omega: self.omega[row],
            fixed: self.is_fixed(row),
        }
    }

    /// All grains as records in tag order.
    pub fn records_by_tag(&self) -> Vec<GrainRecord> {
        self.row_of.iter().map(|&row| self.record(row as usize)).collect()
    }

    /// Every per-grain f64 column, in one fixed order: the single list that [`Grains::permute`]
    /// and the checkpoint walk, so that no store can be forgotten.
    pub fn f64_columns_mut(&mut self) -> [&mut Vec<f64>; 15] {
        [
            &mut self.x,
            &mut self.y,
            &mut self.vx,
            &mut self.vy,
            &mut self.omega,
            &mut self.fx,
            &mut self.fy,
            &mut self.torque,
            &mut self.r,
            &mut self.inv_mass,
            &mut self.inv_inertia,
            &mut self.ext_fx,
            &mut self.ext_fy,
            &mut self.x_build,
            &mut self.y_build,
        ]
    }

    /// Re-orders every per-grain store through `perm` and updates `row_of`; the scratch
    /// vectors are reused, so a re-sort allocates nothing once they have grown.
    pub fn permute(&mut self, perm: &Permutation, scratch: &mut Vec<f64>, tag_scratch: &mut Vec<Tag>) {
        for col in self.f64_columns_mut() {
            perm.apply(col, scratch);
        }
        tag_scratch.clear();
        tag_scratch.extend(perm.new_to_old.iter().map(|&old| self.tag[old as usize]));
        std::mem::swap(&mut self.tag, tag_scratch);
        for (row, &t) in self.tag.iter().enumerate() {
            self.row_of[t as usize] = row as u32;
        }
    }
}

/// A re-ordering of the storage rows: new row `k` holds what old row `new_to_old[k]` held.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Permutation {
    /// Old storage row of each new row.
    pub new_to_old: Vec<u32>,
}

impl Permutation {
    /// Applies the permutation to one column (of any per-grain store), using `scratch` to
    /// avoid an allocation.
    pub fn apply<T: Copy>(&self, col: &mut Vec<T>, scratch: &mut Vec<T>) {
        scratch.clear();
        scratch.extend(self.new_to_old.iter().map(|&old| col[old as usize]));
        std::mem::swap(col, scratch);
    }

    /// True if the permutation leaves every row in place.
    pub fn is_identity(&self) -> bool {
        self.new_to_old.iter().enumerate().all(|(k, &o)| k as u32 == o)
    }

    /// Becomes the permutation that sorts rows by Morton (Z-order) key of their cell, ties
    /// broken by tag so that the order depends on the state only, not on the previous order.
    pub fn sort_by_morton(&mut self, keys: &[u64], tags: &[Tag]) {
        self.new_to_old.clear();
        self.new_to_old.extend(0..keys.len() as u32);
        self.new_to_old.sort_unstable_by_key(|&k| (keys[k as usize], tags[k as usize]));
    }
}

/// Interleaves the bits of two cell coordinates into a Morton (Z-order) key.
pub fn morton_key(cx: u32, cy: u32) -> u64 {
    fn spread(v: u32) -> u64 {
        let mut v = v as u64;
        v = (v | (v << 16)) & 0x0000_FFFF_0000_FFFF;
        v = (v | (v << 8)) & 0x00FF_00FF_00FF_00FF;
        v = (v | (v << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        v = (v | (v << 1)) & 0x5555_5555_5555_5555;
        v
    }
    spread(cx) | (spread(cy) << 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_interleaves_bits() {
        assert_eq!(morton_key(0, 0), 0);
        assert_eq!(morton_key(1, 0), 1);
        assert_eq!(morton_key(0, 1), 2);
        assert_eq!(morton_key(3, 3), 15);
        assert_eq!(morton_key(2, 0), 4);
    }

    #[test]
    fn permutation_moves_every_column_and_keeps_tags_consistent() {
        let recs: Vec<GrainRecord> = (0..5)
            .map(|k| GrainRecord {
                tag: k,
                x: k as f64,
                y: 10.0 + k as f64,
                r: 0.5,
                vx: 0.1 * k as f64,
                vy: 0.0,
                omega: -(k as f64),
                fixed: k == 0,
            })
            .collect();
        let mut g = Grains::from_records(&recs, 1.0);
        let perm = Permutation { new_to_old: vec![4, 2, 0, 1, 3] };
        g.permute(&perm, &mut Vec::new(), &mut Vec::new());
        for t in 0..5u32 {
            let row = g.row_of[t as usize] as usize;
            assert_eq!(g.tag[row], t);
            assert_eq!(g.x[row], t as f64);
            assert_eq!(g.omega[row], -(t as f64));
            assert_eq!(g.is_fixed(row), t == 0);
        }
    }
}
