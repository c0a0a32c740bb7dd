//! Uniform grids for the branch pass's proximity queries: node balls around a
//! point (is it inside some node's ball?) and kept edges near a point.

use crate::mesh::Vec3;

/// A uniform grid of cells over a box, each cell listing ids in one
/// compressed (CSR) array: `ids[start[c]..start[c + 1]]`. The cell size is
/// at least the one asked, grown by 1.25× steps until the box needs at most
/// `budget` cells.
pub(super) struct Cells {
    pub(super) lo: Vec3,
    pub(super) cell: f64,
    pub(super) dims: [usize; 3],
    pub(super) start: Vec<u32>,
    pub(super) ids: Vec<u32>,
}

impl Cells {
    /// The grid over the box from `lo` of extent `ext`, its cells empty.
    pub(super) fn new(lo: Vec3, ext: Vec3, cell: f64, budget: usize) -> Cells {
        let mut cell = cell.max(1e-9);
        let count = |cell: f64| [0, 1, 2].map(|i| (ext[i] / cell) as usize + 1);
        while count(cell).iter().fold(1usize, |n, &d| n.saturating_mul(d)) > budget.max(1) {
            cell *= 1.25;
        }
        let dims = count(cell);
        Cells {
            lo,
            cell,
            dims,
            start: vec![0u32; dims.iter().product::<usize>() + 1],
            ids: Vec::new(),
        }
    }

    /// Lists the ids of the (cell index, id) pairs, each cell in the
    /// pairs' order.
    pub(super) fn fill(&mut self, pairs: &[(usize, u32)]) {
        let n_cells = self.start.len() - 1;
        let mut start = vec![0u32; n_cells + 1];
        for &(c, _) in pairs {
            start[c + 1] += 1;
        }
        for c in 0..n_cells {
            start[c + 1] += start[c];
        }
        let mut next = start.clone();
        let mut ids = vec![0u32; pairs.len()];
        for &(c, id) in pairs {
            ids[next[c] as usize] = id;
            next[c] += 1;
        }
        (self.start, self.ids) = (start, ids);
    }

    /// The cell coordinates of `p`, clamped to the grid.
    pub(super) fn coord(&self, p: Vec3) -> [usize; 3] {
        [0, 1, 2].map(|i| {
            ((p[i] - self.lo[i]) / self.cell)
                .max(0.0)
                .min((self.dims[i] - 1) as f64) as usize
        })
    }

    pub(super) fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// The ids of cells `x0..=x1` of row (y, z), in one slice.
    pub(super) fn row(&self, y: usize, z: usize, x0: usize, x1: usize) -> &[u32] {
        let (a, b) = (self.index([x0, y, z]), self.index([x1, y, z]));
        &self.ids[self.start[a] as usize..self.start[b + 1] as usize]
    }
}

/// Graph edges by the grid cells met by their boxes inflated by the larger
/// ball radius of their ends: every point within that radius of an edge lies
/// in a cell that lists it. Cells of the median inflation (at most eight per
/// edge overall); an edge that would meet over 512 cells is listed apart.
pub(super) struct EdgeGrid {
    pub(super) cells: Cells,
    pub(super) big: Vec<u32>,
}

impl EdgeGrid {
    pub(super) fn new(edges: &[(u32, u32)], pos: &[Vec3], radius: &[f64]) -> EdgeGrid {
        let inflation = |&(a, b): &(u32, u32)| radius[a as usize].max(radius[b as usize]).max(0.0);
        let boxes: Vec<(Vec3, Vec3)> = edges
            .iter()
            .map(|e| {
                let (pa, pb) = (pos[e.0 as usize], pos[e.1 as usize]);
                let r = inflation(e);
                let r = if r.is_finite() { r } else { 0.0 };
                (pa.min(pb) - Vec3::splat(r), pa.max(pb) + Vec3::splat(r))
            })
            .collect();
        let (mut lo, mut hi) = crate::mesh::geometry::bounds(pos);
        for &(a, b) in &boxes {
            lo = lo.min(a);
            hi = hi.max(b);
        }
        let ext = hi - lo;
        let mut sizes: Vec<f64> = boxes.iter().map(|(a, b)| (*b - *a).max_element()).collect();
        sizes.sort_by(f64::total_cmp);
        let median = sizes.get(sizes.len() / 2).copied().unwrap_or(1.0);
        let mut cells = Cells::new(
            lo,
            ext,
            median.max(ext.max_element() / 256.0),
            8 * edges.len(),
        );
        // Each edge's cell range, or `None` for an edge listed apart (over
        // 512 cells, or a radius that is not finite).
        let ranges: Vec<Option<([usize; 3], [usize; 3])>> = edges
            .iter()
            .zip(&boxes)
            .map(|(e, &(a, b))| {
                let (a, b) = (cells.coord(a), cells.coord(b));
                let n = (b[0] - a[0] + 1) * (b[1] - a[1] + 1) * (b[2] - a[2] + 1);
                (n <= 512 && inflation(e).is_finite()).then_some((a, b))
            })
            .collect();
        let mut pairs = Vec::new();
        let mut big = Vec::new();
        for (i, r) in ranges.iter().enumerate() {
            let Some((a, b)) = r else {
                big.push(i as u32);
                continue;
            };
            for z in a[2]..=b[2] {
                for y in a[1]..=b[1] {
                    for x in a[0]..=b[0] {
                        pairs.push((cells.index([x, y, z]), i as u32));
                    }
                }
            }
        }
        cells.fill(&pairs);
        EdgeGrid { cells, big }
    }

    /// The edges that may lie within their radius of `p` (a superset).
    pub(super) fn candidates(&self, p: Vec3) -> impl Iterator<Item = u32> + '_ {
        let [x, y, z] = self.cells.coord(p);
        self.cells.row(y, z, x, x).iter().chain(&self.big).copied()
    }
}

/// A uniform grid of node centres for "is p inside some node's ball"
/// queries, searched shell by shell outwards from `p`: nearly every query
/// is answered by a node a few cells away. Cells of a quarter of the median
/// radius (at most 32 per node). The shells reach the 95th-percentile
/// radius; the larger balls are then checked one by one.
pub(super) struct Grid {
    pub(super) cells: Cells,
    /// Radius reached by the shell search (95th percentile).
    pub(super) r_max: f64,
    /// Nodes with a larger radius.
    pub(super) big: Vec<u32>,
}

impl Grid {
    pub(super) fn new(pos: &[Vec3], radius: &[f64]) -> Grid {
        let (lo, hi) = crate::mesh::geometry::bounds(pos);
        let mut rs: Vec<f64> = radius.iter().copied().filter(|r| r.is_finite()).collect();
        rs.sort_by(f64::total_cmp);
        let median = rs.get(rs.len() / 2).copied().unwrap_or(1.0).max(1e-9);
        let ext = hi - lo;
        let mut cells = Cells::new(
            lo,
            ext,
            (0.25 * median).max(ext.max_element() / 1024.0),
            32 * pos.len(),
        );
        let pairs: Vec<(usize, u32)> = (pos.iter().enumerate())
            .map(|(v, &p)| (cells.index(cells.coord(p)), v as u32))
            .collect();
        cells.fill(&pairs);
        let r_max = rs.get(rs.len() * 95 / 100).copied().unwrap_or(0.0);
        let big = (0..pos.len() as u32)
            .filter(|&v| radius[v as usize] > r_max)
            .collect();
        Grid { cells, r_max, big }
    }

    /// Whether some node `m` with `ok(m)` has `p` within `max(r_m, floor)`.
    pub(super) fn any_covering(
        &self,
        p: Vec3,
        floor: f64,
        ok: impl Fn(u32) -> bool,
        pos: &[Vec3],
        radius: &[f64],
    ) -> bool {
        let hit = |m: u32| pos[m as usize].distance(p) <= radius[m as usize].max(floor) && ok(m);
        let g = &self.cells;
        let dims = g.dims.map(|d| d as i64);
        let c = g.coord(p).map(|x| x as i64);
        // Every node within `reach` of p lies in the shells up to `last`.
        let reach = self.r_max.max(floor);
        // (Beyond the largest dimension every shell lies outside the grid.)
        let last = ((reach / g.cell).ceil() as i64 + 1).min(*dims.iter().max().unwrap_or(&1));
        let cells_row = |y: i64, z: i64, x0: i64, x1: i64| -> &[u32] {
            let (x0, x1) = (x0.max(0), x1.min(dims[0] - 1));
            if y < 0 || y >= dims[1] || z < 0 || z >= dims[2] || x0 > x1 {
                return &[];
            }
            g.row(y as usize, z as usize, x0 as usize, x1 as usize)
        };
        for s in 0..=last {
            // The shell at Chebyshev distance s: whole rows on its two
            // z faces and two y faces, the two x ends elsewhere.
            for dz in -s..=s {
                for dy in -s..=s {
                    let (y, z) = (c[1] + dy, c[2] + dz);
                    let rows = if dz.abs() == s || dy.abs() == s {
                        [cells_row(y, z, c[0] - s, c[0] + s), &[][..]]
                    } else {
                        [
                            cells_row(y, z, c[0] - s, c[0] - s),
                            cells_row(y, z, c[0] + s, c[0] + s),
                        ]
                    };
                    if rows.iter().any(|r| r.iter().any(|&m| hit(m))) {
                        return true;
                    }
                }
            }
            if s > 0 && ((s - 1) as f64) * g.cell > reach {
                break;
            }
        }
        // Larger balls may reach p from farther away.
        self.big.iter().any(|&m| hit(m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustc_hash::FxHashSet as HashSet;

    pub(super) fn random_points(n: usize, seed: u64) -> (Vec<Vec3>, Vec<f64>) {
        let mut raw = crate::xorshift(seed);
        let mut rnd = move || (raw() >> 11) as f64 / (1u64 << 53) as f64;
        let mut pos = Vec::new();
        let mut radius = Vec::new();
        for i in 0..n {
            // Clustered along a curve, as shrunk positions are, with a few far out.
            let t = rnd();
            let p = Vec3::new(t, (3.0 * t).sin() * 0.3, 0.1 * rnd());
            pos.push(if i % 50 == 0 { p * 3.0 } else { p });
            let r = 0.02 + 0.05 * rnd();
            radius.push(if i % 37 == 0 { r * 20.0 } else { r });
        }
        (pos, radius)
    }

    /// The shell search answers exactly as trying every node does.
    #[test]
    pub(super) fn ball_grid_answers_as_brute_force() {
        let (pos, radius) = random_points(3000, 7);
        let grid = Grid::new(&pos, &radius);
        let (q, _) = random_points(400, 99);
        let mut hits = 0;
        for (i, &p) in q.iter().enumerate() {
            let floor = [0.0, 0.01, 0.08, 0.5][i % 4];
            let ok = |m: u32| m % 3 != 0 && (pos[m as usize] - p).x >= -0.05;
            let want = (0..pos.len() as u32)
                .any(|m| pos[m as usize].distance(p) <= radius[m as usize].max(floor) && ok(m));
            assert_eq!(
                grid.any_covering(p, floor, ok, &pos, &radius),
                want,
                "query {i}"
            );
            hits += want as usize;
        }
        assert!(hits > 0 && hits < q.len(), "{hits} of {} covered", q.len());
    }

    /// Every edge within its ends' larger radius of a point is a candidate.
    #[test]
    pub(super) fn edge_grid_candidates_hold_every_near_edge() {
        let (pos, radius) = random_points(2000, 3);
        let edges: Vec<(u32, u32)> = (0..1999u32).step_by(2).map(|i| (i, i + 1)).collect();
        let grid = EdgeGrid::new(&edges, &pos, &radius);
        let (q, _) = random_points(300, 11);
        let mut near = 0;
        for &p in &q {
            let cand: HashSet<u32> = grid.candidates(p).collect();
            for (i, &(a, b)) in edges.iter().enumerate() {
                let r = radius[a as usize].max(radius[b as usize]);
                let d = crate::skeleton::edge_swap::seg_dist(p, pos[a as usize], pos[b as usize]);
                if d <= r {
                    near += 1;
                    assert!(cand.contains(&(i as u32)), "edge {i} at {d} ≤ {r} missed");
                }
            }
        }
        assert!(near > 100, "only {near} near pairs");
    }
}
