//! Shortest-path searches over the surface vertices: an f64 heap key with
//! the total order and per-search distances reset in time proportional to
//! what the last search reached.

/// Distances and predecessors of one shortest-path search over the surface
/// vertices, reset between searches in time proportional to what the last
/// one reached.
pub(super) struct Search {
    pub(super) dist: Vec<f64>,
    pub(super) prev: Vec<u32>,
    pub(super) touched: Vec<u32>,
}

impl Search {
    pub(super) fn new(n: usize) -> Search {
        Search {
            dist: vec![f64::INFINITY; n],
            prev: vec![u32::MAX; n],
            touched: Vec::new(),
        }
    }

    /// Forgets the last search and starts one at `u`.
    pub(super) fn start(&mut self, u: u32) {
        for &t in &self.touched {
            self.dist[t as usize] = f64::INFINITY;
            self.prev[t as usize] = u32::MAX;
        }
        self.touched.clear();
        self.dist[u as usize] = 0.0;
        self.touched.push(u);
    }

    /// Records `y` at distance `nd` through `x` if that is shorter.
    pub(super) fn relax(&mut self, y: u32, nd: f64, x: u32) -> bool {
        let shorter = nd < self.dist[y as usize];
        if shorter {
            if self.dist[y as usize].is_infinite() {
                self.touched.push(y);
            }
            self.dist[y as usize] = nd;
            self.prev[y as usize] = x;
        }
        shorter
    }

    /// The path found, `v` back to `u`.
    pub(super) fn path(&self, u: u32, v: u32) -> Option<Vec<u32>> {
        let mut path = vec![v];
        while let Some(&last) = path.last() {
            if last == u {
                return Some(path);
            }
            let p = self.prev[last as usize];
            if p == u32::MAX {
                return None;
            }
            path.push(p);
        }
        None
    }
}

/// An f64 with the total order, as a heap key.
#[derive(Clone, Copy, Debug)]
pub(super) struct OrdF(pub(super) f64);
crate::order_from_cmp!(OrdF);
impl Ord for OrdF {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}
