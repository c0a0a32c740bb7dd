//! Nearest-site queries over a uniform grid: the site nearest to a point,
//! ties to the lowest site index — exactly what a linear scan in index order
//! with a strict `<` returns, in about constant time per query.

use super::{geometry, Vec3};

/// Rings searched around a query's cell before a linear scan.
const RINGS: usize = 6;

/// A uniform grid over `sites` (and the region the queries come from).
pub struct PointGrid<'a> {
    sites: &'a [Vec3],
    lo: Vec3,
    h: f64,
    dims: [usize; 3],
    /// Sites of cell `c`: `items[start[c]..start[c + 1]]`, ascending.
    start: Vec<u32>,
    items: Vec<u32>,
}

impl<'a> PointGrid<'a> {
    /// A grid with about one site per cell over the box of `sites` and
    /// `region` (the points that will be queried).
    pub fn new(sites: &'a [Vec3], region: &[Vec3]) -> Self {
        if sites.is_empty() {
            return PointGrid {
                sites,
                lo: Vec3::ZERO,
                h: 1.0,
                dims: [1, 1, 1],
                start: vec![0; 2],
                items: Vec::new(),
            };
        }
        let (mut lo, mut hi) = geometry::bounds(sites);
        if !region.is_empty() {
            let (a, b) = geometry::bounds(region);
            (lo, hi) = (lo.min(a), hi.max(b));
        }
        let ext = (hi - lo).max(Vec3::splat(1e-300));
        let n = sites.len().max(1) as f64;
        // Cell edge from the box volume per site, at most 128 cells per axis.
        let mut h = (ext.x * ext.y * ext.z / n).cbrt();
        let longest = ext.max_element();
        if !(h.is_finite() && h > 0.0) || longest / h > 128.0 {
            h = longest / 128.0;
        }
        let h = h.max(f64::MIN_POSITIVE);
        let dims = [ext.x, ext.y, ext.z].map(|e| ((e / h) as usize + 1).min(129));
        let mut grid = PointGrid {
            sites,
            lo,
            h,
            dims,
            start: vec![0; dims[0] * dims[1] * dims[2] + 1],
            items: vec![0; sites.len()],
        };
        let cells: Vec<usize> = sites.iter().map(|&p| grid.flat(grid.cell(p))).collect();
        for &c in &cells {
            grid.start[c + 1] += 1;
        }
        for c in 0..grid.start.len() - 1 {
            grid.start[c + 1] += grid.start[c];
        }
        let mut fill = grid.start.clone();
        for (i, &c) in cells.iter().enumerate() {
            grid.items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        grid
    }

    fn cell(&self, p: Vec3) -> [usize; 3] {
        let t = (p - self.lo) / self.h;
        let c = |x: f64, d: usize| (x.max(0.0) as usize).min(d - 1);
        [
            c(t.x, self.dims[0]),
            c(t.y, self.dims[1]),
            c(t.z, self.dims[2]),
        ]
    }

    fn flat(&self, [x, y, z]: [usize; 3]) -> usize {
        (z * self.dims[1] + y) * self.dims[0] + x
    }

    /// The site nearest to `p` (lowest index among equals); `None` without sites.
    pub fn nearest(&self, p: Vec3) -> Option<u32> {
        let c = self.cell(p);
        let mut best: Option<(f64, u32)> = None;
        let take = |best: &mut Option<(f64, u32)>, i: u32| {
            let d2 = self.sites[i as usize].distance_squared(p);
            if best.is_none_or(|(b, j)| d2 < b || (d2 == b && i < j)) {
                *best = Some((d2, i));
            }
        };
        let reach = self.dims.iter().max().copied().unwrap_or(1);
        for r in 0..=reach.min(RINGS) {
            self.ring(c, r, &mut |i| take(&mut best, i));
            // A site outside rings 0..=r is at least r·h from `p` (less a
            // rounding slack), so a strictly nearer one ends the search.
            if let Some((d2, i)) = best {
                let bound = (r as f64 - 1e-6).max(0.0) * self.h;
                if d2 < bound * bound || r == reach {
                    return Some(i);
                }
            }
        }
        // Far from every site (a sparse corner of the grid): scan them all.
        for i in 0..self.sites.len() as u32 {
            take(&mut best, i);
        }
        best.map(|b| b.1)
    }

    /// Calls `f` for every site in the cells at Chebyshev distance `r` from `c`.
    fn ring(&self, c: [usize; 3], r: usize, f: &mut impl FnMut(u32)) {
        let range = |k: usize| {
            let lo = c[k].saturating_sub(r);
            let hi = (c[k] + r).min(self.dims[k] - 1);
            lo..=hi
        };
        for z in range(2) {
            for y in range(1) {
                for x in range(0) {
                    let d = [x, y, z]
                        .iter()
                        .zip(&c)
                        .map(|(&a, &b)| a.abs_diff(b))
                        .max()
                        .unwrap_or(0);
                    if d != r {
                        continue;
                    }
                    let cell = self.flat([x, y, z]);
                    for &i in &self.items[self.start[cell] as usize..self.start[cell + 1] as usize]
                    {
                        f(i);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equals_a_linear_scan_with_ties_to_the_lowest_index() {
        // Pseudo-random sites with exact duplicates, queries inside and out.
        let r = |i: u64| ((i.wrapping_mul(2654435761) % 1000) as f64) / 100.0;
        let mut sites: Vec<Vec3> = (0..500u64)
            .map(|i| Vec3::new(r(i), r(i + 7) * 0.3, r(i + 13) * 0.1))
            .collect();
        sites.extend_from_slice(&sites.clone()[..50]);
        let queries: Vec<Vec3> = (0..2000u64)
            .map(|i| Vec3::new(r(i + 3) * 1.2 - 1.0, r(i + 5) * 0.5, r(i + 11) * 0.2))
            .chain(sites.iter().copied())
            .collect();
        let grid = PointGrid::new(&sites, &queries);
        for &q in &queries {
            let scan = (0..sites.len() as u32).min_by(|&a, &b| {
                sites[a as usize]
                    .distance_squared(q)
                    .total_cmp(&sites[b as usize].distance_squared(q))
            });
            assert_eq!(grid.nearest(q), scan, "{q:?}");
        }
        assert_eq!(PointGrid::new(&[], &queries).nearest(Vec3::ZERO), None);
    }
}
