//! Branch removal by salience (Eq. 5.6), the branch decomposition, and the
//! surface-vertex → node map.
//!
//! A branch is a chain from a tip (degree 1) to the first junction
//! (degree ≥ 3). Its salience is
//! `S(b) = Σ_x MSP(t(x)) / (r(x)³ (c_dev(t(x)) + 1)) · dx` with
//! `r(x) = MSP(t(x))² / (8π² |x − t(x)|) + |x − t(x)|/2`, all lengths
//! divided by `r_M` ([`reference_length`]: 0.67 √area, not the thesis's half
//! bounding-box diagonal, which moves with the pose). Branches below the
//! threshold are removed, least salient first, as long as their junction
//! keeps at least two other edges and they stand for less than 40 % of their
//! component's vertices. Rounds repeat until nothing is removed. A higher
//! threshold gives no more branches (the level of detail is monotone; the
//! test sweeps the cow from 0 to 10⁶).

use crate::mesh::Vec3;
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};

/// Eq. 5.6's inscribed-ball radius for a node at `x` with surface point `t`,
/// capped at `MSP/2π`: no ball inside a slice of perimeter MSP is larger
/// (isoperimetric inequality), and the formula blows up when a poor slice
/// puts `x` next to `t`. With `a = MSP/2π` and `d = |x − t|` the formula is
/// `a²/2d + d/2 = a + (a − d)²/2d ≥ a`, so the cap always applies: the
/// result is `MSP/2π` (to rounding) — the radius of the circle of the
/// slice's perimeter, whatever the distance.
pub fn ball_radius(msp: f64, x: Vec3, t: Vec3) -> f64 {
    let d = x.distance(t).max(1e-12);
    let r = msp * msp / (8.0 * std::f64::consts::PI.powi(2) * d) + d / 2.0;
    r.min(msp / std::f64::consts::TAU)
}

/// Eq. 5.6's normalising length `r_M` for a mesh of surface area `area`:
/// `0.67 √area`.
///
/// The thesis divides by half the bounding-box diagonal. Eq. 5.6 is
/// proportional to `r_M` (it sums `MSP · dx / r³`), and the diagonal changes
/// whenever a limb moves: across the Sumner cat's ten poses it spans 0.55–0.91
/// for a √area of 0.59–0.62, so the crouching cats' legs scored 35–40 % below
/// the standing cat's and fell under the threshold. An articulated pose
/// change is close to an isometry, which keeps the area. The factor makes
/// `r_M` half the diagonal of a shape whose diagonal is 1.34 √area — the
/// horse's (40 k: 1.343, 97 k: 1.336; 1.03–1.69 on the shared models), on
/// which the default threshold was set —, so it keeps its meaning there. To
/// reproduce the thesis's normalisation, multiply a threshold by
/// `diagonal / (1.34 √area)`.
pub fn reference_length(area: f64) -> f64 {
    0.67 * area.sqrt()
}

pub struct Graph {
    pub adj: Vec<HashSet<u32>>,
    pub alive: Vec<bool>,
}

impl Graph {
    pub fn new(n: usize, edges: &[(u32, u32)]) -> Graph {
        let mut adj = vec![HashSet::default(); n];
        for &(a, b) in edges {
            adj[a as usize].insert(b);
            adj[b as usize].insert(a);
        }
        Graph {
            adj,
            alive: vec![true; n],
        }
    }

    /// The edges between live nodes, `(a, b)` with `a < b`, sorted.
    pub fn edges(&self) -> Vec<(u32, u32)> {
        let mut edges: Vec<(u32, u32)> = Vec::new();
        for u in 0..self.adj.len() as u32 {
            if self.alive[u as usize] {
                edges.extend(
                    self.adj[u as usize]
                        .iter()
                        .filter(|&&v| u < v)
                        .map(|&v| (u, v)),
                );
            }
        }
        edges.sort_unstable();
        edges
    }

    /// Replaces the path `old` (its edges; its interior nodes die) by the
    /// path `new` between the same ends (its interior nodes come alive and
    /// are marked `used`).
    fn splice(&mut self, old: &[u32], new: &[u32], used: &mut [bool]) {
        for w in old.windows(2) {
            self.adj[w[0] as usize].remove(&w[1]);
            self.adj[w[1] as usize].remove(&w[0]);
        }
        for &x in &old[1..old.len() - 1] {
            self.alive[x as usize] = false;
        }
        for w in new.windows(2) {
            self.adj[w[0] as usize].insert(w[1]);
            self.adj[w[1] as usize].insert(w[0]);
        }
        for &x in &new[1..new.len() - 1] {
            self.alive[x as usize] = true;
            used[x as usize] = true;
        }
    }

    pub fn degree(&self, v: u32) -> usize {
        self.adj[v as usize].len()
    }

    /// From tip `t`, the chain up to (not including) the first node of degree
    /// ≠ 2, and that node; `None` if the walk ends at another tip.
    fn chain(&self, t: u32) -> Option<(Vec<u32>, u32)> {
        let mut chain = vec![t];
        let mut prev = u32::MAX;
        let mut cur = t;
        loop {
            let next = self.adj[cur as usize]
                .iter()
                .copied()
                .find(|&w| w != prev)?;
            let d = self.degree(next);
            if d >= 3 {
                return Some((chain, next));
            }
            if d == 1 || next == t {
                return None;
            }
            chain.push(next);
            prev = cur;
            cur = next;
        }
    }

    fn remove_node(&mut self, v: u32) {
        let nb: Vec<u32> = self.adj[v as usize].drain().collect();
        for w in nb {
            self.adj[w as usize].remove(&v);
        }
        self.alive[v as usize] = false;
    }
}

/// Per-node inputs of the salience.
pub struct Salience<'a> {
    pub pos: &'a [Vec3],
    /// Per node, [`ball_radius`] of its position and surface vertex.
    pub radius: &'a [f64],
    pub msp: &'a [f64],
    pub dev: &'a [f64],
    /// r_M ([`reference_length`]).
    pub scale: f64,
}

impl Salience<'_> {
    /// Eq. 5.6 over a chain ending at `junction`.
    pub fn of_chain(&self, chain: &[u32], junction: u32) -> f64 {
        let n = |v: u32| v as usize;
        let mut s = 0.0;
        for (i, &v) in chain.iter().enumerate() {
            let next = chain.get(i + 1).copied().unwrap_or(junction);
            let dx = self.pos[n(v)].distance(self.pos[n(next)]) / self.scale;
            let msp = self.msp[n(v)] / self.scale;
            let r = self.radius[n(v)] / self.scale;
            s += msp / (r.powi(3) * (self.dev[n(v)] + 1.0)) * dx;
        }
        s
    }
}

/// The share of its component's vertices from which a chain is the trunk,
/// never removed by [`prune`]. It was one half until lion-06 lost a
/// chain standing for 48 % of its vertices — its rear body with both hind
/// legs, salience 375 — and kept only tail, spine and a foreleg (8.6 % of
/// the vertices as nodes). Over the 41 closed models and poses of the
/// sweeps, the largest chain removed at the default threshold stands for
/// 28 % (a TOSCA horse), so any share in (0.28, 0.48] gives the same
/// skeletons but lion-06's (README, Skeleton).
pub const TRUNK_SHARE: f64 = 0.4;

/// Greedy lazy removal of tip chains, smallest `value` first, while it is
/// at most `limit` and at most `removals` chains have gone. Removing a
/// chain can only lengthen the chains through its junction, and every value
/// used here only grows with the chain, so a popped value that is still
/// current is the true minimum.
///
/// `weight[x]`: the surface vertices node `x` stands for (itself and the
/// nodes merged into it); a removed chain's weight goes to its junction. A
/// chain that stands for `trunk[j]` vertices or more ([`TRUNK_SHARE`] of its
/// component's) is never removed: it is the trunk, not a branch (a thick
/// body's Eq. 5.6 salience is low; once its side branches are gone the
/// trunk is a tip chain too — the curled Sumner cat-07 lost body, legs and
/// tail and kept its head). Weights only grow, so a chain once protected
/// stays protected.
fn remove_tips(
    g: &mut Graph,
    weight: &mut [u64],
    trunk: &[u64],
    limit: f64,
    mut removals: usize,
    mut value: impl FnMut(&Graph, &[u32], u32) -> f64,
    mut keep: impl FnMut(u32) -> bool,
) {
    use std::cmp::Reverse;
    let n = g.adj.len();
    let mut heap = std::collections::BinaryHeap::new();
    for t in 0..n as u32 {
        if g.alive[t as usize] && g.degree(t) == 1 {
            if let Some((c, j)) = g.chain(t) {
                heap.push(Reverse((OrdF(value(g, &c, j)), t)));
            }
        }
    }
    while let Some(Reverse((OrdF(v), t))) = heap.pop() {
        if v > limit || removals == 0 {
            break;
        }
        if !g.alive[t as usize] || g.degree(t) != 1 {
            continue;
        }
        let Some((chain, j)) = g.chain(t) else {
            continue;
        };
        let now = value(g, &chain, j);
        if now > v {
            heap.push(Reverse((OrdF(now), t)));
            continue;
        }
        let w: u64 = chain.iter().map(|&x| weight[x as usize]).sum();
        if w >= trunk[j as usize] || keep(t) {
            continue;
        }
        for &x in &chain {
            g.remove_node(x);
        }
        weight[j as usize] += w;
        removals -= 1;
    }
}

/// Which branches [`prune`] keeps, after the hairs and redundant strands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cut<'a> {
    /// Those whose Eq. 5.6 salience is above the threshold (0: no pruning
    /// at all, not even of hairs).
    Salience(f64),
    /// The `n` most salient tips: branches are removed least salient first
    /// until `n` tips are left — the same removals as a threshold, stopped
    /// after a count instead of at a value. Each removal takes exactly one
    /// tip (its junction keeps two other edges), so `n` tips remain unless
    /// the hair pass left fewer or the trunk stops the removals first.
    Tips(usize),
    /// One branch per limb: per node (surface vertex) the limb part it lies
    /// in, or [`CORE`] for a body part. Branches are removed least salient
    /// first (Eq. 5.6) while their tip lies in a body part or shares its
    /// limb with another tip, so each limb keeps its most salient branch and
    /// the tip count is the number of limbs the skeleton reaches — however
    /// the salience values move with the pose.
    Parts(&'a [u32]),
}

/// [`Cut::Parts`]'s label of a node in a body (core) part.
pub const CORE: u32 = u32::MAX;

/// Removes, first, hairs and redundant strands (a tip chain that stays
/// within 1.5 ball radii of its junction, or whose tip lies inside the ball
/// of a node beside or beyond it), then branches by Eq. 5.6 salience as
/// `cut` says. The surface-vertex → node map is made afterwards, by
/// [`grow_regions`].
///
/// With `surface` (the mesh's edge graph and vertex positions; node `v` is
/// surface vertex `v`), a strand of more than [`SHORT_STRAND`] nodes is
/// redundant only if its tip's surface vertex is also within twice their
/// straight distance of the covering node's along the surface: a second
/// strand down one limb ends beside the first on the same limb, but a
/// tail curled back over the rump ends beside the body only through the air
/// (the TOSCA horse0's tail lay inside a body node's ball and was dropped).
pub fn prune(g: &mut Graph, sal: &Salience, cut: Cut, surface: Option<SurfaceGraph>) {
    let n = g.adj.len();
    if matches!(cut, Cut::Salience(t) if t <= 0.0) {
        return;
    }
    let radius = sal.radius;
    let grid = Grid::new(sal.pos, radius);
    // The trunk's share of the node count of each node's connected component.
    let mut weight = vec![1u64; n];
    let mut trunk = vec![0u64; n];
    let mut seen = vec![false; n];
    for s in 0..n {
        if seen[s] || !g.alive[s] {
            continue;
        }
        let (mut comp, mut stack) = (vec![s as u32], vec![s as u32]);
        seen[s] = true;
        while let Some(x) = stack.pop() {
            for &y in &g.adj[x as usize] {
                if !seen[y as usize] {
                    seen[y as usize] = true;
                    comp.push(y);
                    stack.push(y);
                }
            }
        }
        let h = (comp.len() as f64 * TRUNK_SHARE).ceil() as u64;
        for x in comp {
            trunk[x as usize] = h;
        }
    }
    // Tips left per limb part (removing a tip chain never makes a new tip:
    // its junction keeps two other edges). Without `Cut::Parts` every node
    // is in the body and nothing is kept by this rule.
    let limb_of = |t: u32| match cut {
        Cut::Parts(part) => part.get(t as usize).copied().unwrap_or(CORE),
        _ => CORE,
    };
    let mut tips_in: HashMap<u32, usize> = HashMap::default();
    for t in 0..n as u32 {
        if g.alive[t as usize] && g.degree(t) == 1 && limb_of(t) != CORE {
            *tips_in.entry(limb_of(t)).or_default() += 1;
        }
    }
    // A limb's last tip stays, in the hair pass too (a tail lying along a
    // leg or the body ends inside their balls, but it is the tail).
    let mut keep = |t: u32| match tips_in.get_mut(&limb_of(t)) {
        Some(&mut 1) => true,
        Some(left) => {
            *left -= 1;
            false
        }
        None => false,
    };
    // The nodes of the chain being valued: `mark[x] == stamp`.
    let (mut mark, mut stamp) = (vec![0u32; n], 0u32);
    let surface_reach = surface.map(|sg| std::cell::RefCell::new(SurfaceReach::new(sg)));
    remove_tips(
        g,
        &mut weight,
        &trunk,
        1.5,
        usize::MAX,
        |g, chain, j| {
            let pj = sal.pos[j as usize];
            let tip = sal.pos[chain[0] as usize];
            let dir = (tip - pj).normalize_or_zero();
            stamp += 1;
            for &x in chain {
                mark[x as usize] = stamp;
            }
            // Long strands: the coverer must be near along the surface too.
            let reach = surface_reach
                .as_ref()
                .filter(|_| chain.len() > SHORT_STRAND);
            // Strands ending at the same place: near a limb's end the balls are
            // tiny, so half the junction's radius is the least distance that counts.
            let covered = grid.any_covering(
                tip,
                0.5 * radius[j as usize],
                |m| {
                    g.alive[m as usize]
                        && mark[m as usize] != stamp
                        && (sal.pos[m as usize] - tip).dot(dir) >= -0.25 * radius[m as usize]
                        && reach.is_none_or(|r| r.borrow_mut().near(chain[0], m))
                },
                sal.pos,
                radius,
            );
            if covered {
                return 0.0;
            }
            let extent = chain
                .iter()
                .map(|&v| sal.pos[v as usize].distance(pj))
                .fold(0.0, f64::max);
            extent / radius[j as usize].max(1e-12)
        },
        &mut keep,
    );
    let (limit, removals) = match cut {
        Cut::Salience(t) => (t, usize::MAX),
        Cut::Tips(k) => {
            let tips = (0..n).filter(|&t| g.alive[t] && g.degree(t as u32) == 1);
            (f64::INFINITY, tips.count().saturating_sub(k))
        }
        Cut::Parts(_) => (f64::INFINITY, usize::MAX),
    };
    remove_tips(
        g,
        &mut weight,
        &trunk,
        limit,
        removals,
        |_, chain, j| sal.of_chain(chain, j),
        &mut keep,
    );
}

/// Strands of at most this many nodes (hairs) are redundant whenever a
/// ball covers their tip ([`prune`]).
pub const SHORT_STRAND: usize = 8;

/// The surface as a graph: each vertex's neighbours and the positions.
#[derive(Clone, Copy)]
pub struct SurfaceGraph<'a> {
    pub adj: &'a [Vec<u32>],
    pub pos: &'a [Vec3],
}

/// Whether two surface vertices are near along the surface: an A* search
/// over [`Search`] (the straight distance to the target bounds what is
/// left, so it explores an ellipse around the two, not a disk).
struct SurfaceReach<'a> {
    sg: SurfaceGraph<'a>,
    search: Search,
    heap: std::collections::BinaryHeap<std::cmp::Reverse<(OrdF, u32)>>,
}

impl<'a> SurfaceReach<'a> {
    fn new(sg: SurfaceGraph<'a>) -> Self {
        SurfaceReach {
            sg,
            search: Search::new(sg.pos.len()),
            heap: Default::default(),
        }
    }

    /// Whether `b` lies within twice its straight distance from `a` along
    /// the surface (edge paths).
    fn near(&mut self, a: u32, b: u32) -> bool {
        let p = self.sg.pos;
        let to_b = |x: u32| p[x as usize].distance(p[b as usize]);
        let budget = 2.0 * to_b(a);
        self.search.start(a);
        self.heap.clear();
        self.heap.push(std::cmp::Reverse((OrdF(to_b(a)), a)));
        while let Some(std::cmp::Reverse((OrdF(f), x))) = self.heap.pop() {
            if x == b {
                return true;
            }
            if f > budget {
                return false;
            }
            let d = self.search.dist[x as usize];
            if f > d + to_b(x) {
                continue;
            }
            for &y in &self.sg.adj[x as usize] {
                let nd = d + p[x as usize].distance(p[y as usize]);
                if self.search.relax(y, nd, x) {
                    self.heap.push(std::cmp::Reverse((OrdF(nd + to_b(y)), y)));
                }
            }
        }
        false
    }
}

/// Contracts every junction-to-junction chain shorter than `ratio` times the
/// larger ball radius of its ends, shortest (relative to that radius) first:
/// its interior nodes die and the end with the smaller radius (the higher id
/// on a tie) hands its other edges to the one kept. Two junctions that close
/// are one junction split by the degeneration's order (at 0.01–0.14 r on the
/// test models); as two, they leave a branch — a bone — of almost no length.
/// A chain is contracted only when no other path of one or two edges joins
/// its ends (that would become a loop or a double edge), so the graph stays
/// simple and contracting a path between two distinct nodes keeps its
/// homotopy type: the cycles stay. Returns the edges added, `(kept, w)`.
pub fn merge_close_junctions(
    g: &mut Graph,
    pos: &[Vec3],
    radius: &[f64],
    ratio: f64,
) -> Vec<(u32, u32)> {
    let mut added = Vec::new();
    loop {
        let mut best: Option<(f64, Vec<u32>)> = None;
        for chain in decompose(g) {
            let (a, b) = (chain[0], chain[chain.len() - 1]);
            if a == b || g.degree(a) < 3 || g.degree(b) < 3 {
                continue;
            }
            let len: f64 = chain
                .windows(2)
                .map(|w| pos[w[0] as usize].distance(pos[w[1] as usize]))
                .sum();
            let rel = len / radius[a as usize].max(radius[b as usize]).max(1e-300);
            if rel >= ratio || best.as_ref().is_some_and(|(r, c)| (r, c) <= (&rel, &chain)) {
                continue;
            }
            // No other short path between the ends.
            let inner = &chain[1..chain.len() - 1];
            let direct = !inner.is_empty() && g.adj[a as usize].contains(&b);
            let common = g.adj[a as usize]
                .iter()
                .any(|w| !inner.contains(w) && g.adj[b as usize].contains(w));
            if !direct && !common {
                best = Some((rel, chain));
            }
        }
        let Some((_, chain)) = best else {
            return added;
        };
        let (a, b) = (chain[0], chain[chain.len() - 1]);
        let (keep, gone) = if (radius[b as usize], a) > (radius[a as usize], b) {
            (b, a)
        } else {
            (a, b)
        };
        for &x in &chain[1..chain.len() - 1] {
            g.remove_node(x);
        }
        g.adj[keep as usize].remove(&gone);
        g.adj[gone as usize].remove(&keep);
        let nb: Vec<u32> = g.adj[gone as usize].iter().copied().collect();
        g.remove_node(gone);
        for w in nb {
            g.adj[keep as usize].insert(w);
            g.adj[w as usize].insert(keep);
            added.push((keep, w));
        }
    }
}

/// Dense nodes (thesis §5.2.5): pruned nodes that lie along a kept edge —
/// projection inside the segment, within the ball radius interpolated
/// between its ends, the nearest such edge — are put back on that edge, and
/// each added node moves onto its edge (at its own slice centroid the chain
/// zigzagged by up to a ball radius; `pos` is updated). Returns nodes added.
///
/// Of the `n` candidates of an edge, `round(fraction · n)` go back, evenly
/// spread over them in order along the edge, so that a dense node stands for
/// about `1 / fraction` surface vertices at any resolution; none closer than
/// `min_gap` to the previous node or to the edge's far end.
///
/// Any kept edge qualifies, not only the edges of the junction a node was
/// pruned into: a hair's nodes often lie along the core path a few
/// junctions away (the 29 k armadillo keeps 10.5 % of its vertices instead
/// of 6.3 %, README).
pub fn densify(
    g: &mut Graph,
    pos: &mut [Vec3],
    radius: &[f64],
    fraction: f64,
    min_gap: f64,
) -> usize {
    use rayon::prelude::*;
    let n = g.adj.len();
    // Sorted, so that exact ties go to the same edge whatever the set order.
    let kept_edges = g.edges();
    // The nearest kept edge along which each pruned node lies: (t from a,
    // edge); equal distances go to the first edge in sorted order. Only the
    // edges whose inflated boxes meet the node's cell can hold it.
    let grid = EdgeGrid::new(&kept_edges, pos, radius);
    let along: Vec<Option<(f64, (u32, u32))>> = (0..n)
        .into_par_iter()
        .map(|v| {
            if g.alive[v] {
                return None;
            }
            let pv = pos[v];
            let mut best: Option<(f64, u32, f64)> = None;
            for i in grid.candidates(pv) {
                let (a, b) = kept_edges[i as usize];
                let (pa, pb) = (pos[a as usize], pos[b as usize]);
                let d = pb - pa;
                let l2 = d.length_squared();
                if l2 <= 0.0 {
                    continue;
                }
                let t = (pv - pa).dot(d) / l2;
                if t <= 0.0 || t >= 1.0 {
                    continue;
                }
                let dist = pv.distance(pa + d * t);
                let r = (1.0 - t) * radius[a as usize] + t * radius[b as usize];
                if dist <= r && best.is_none_or(|x| (dist, i) < (x.0, x.1)) {
                    best = Some((dist, i, t));
                }
            }
            best.map(|(_, i, t)| (t, kept_edges[i as usize]))
        })
        .collect();
    // Candidates per undirected kept edge (a < b): (t from a, node).
    let mut per_edge: rustc_hash::FxHashMap<(u32, u32), Vec<(f64, u32)>> = Default::default();
    for (v, c) in along.into_iter().enumerate() {
        if let Some((t, ab)) = c {
            per_edge.entry(ab).or_default().push((t, v as u32));
        }
    }
    let mut keys: Vec<(u32, u32)> = per_edge.keys().copied().collect();
    keys.sort_unstable();
    let mut added = 0;
    let mut on_edge = Vec::new();
    for (a, b) in keys {
        let mut c = per_edge.remove(&(a, b)).unwrap_or_default();
        c.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let (pa, pb) = (pos[a as usize], pos[b as usize]);
        let len = pa.distance(pb);
        let mut chosen = Vec::new();
        let mut last = 0.0;
        let k = (fraction * c.len() as f64).round() as usize;
        for i in 0..k {
            let (t, v) = c[((i as f64 + 0.5) * c.len() as f64 / k as f64) as usize];
            if (t - last) * len >= min_gap && (1.0 - t) * len >= min_gap {
                chosen.push((t, v));
                last = t;
            }
        }
        if chosen.is_empty() {
            continue;
        }
        g.adj[a as usize].remove(&b);
        g.adj[b as usize].remove(&a);
        let mut prev = a;
        for &(t, v) in &chosen {
            on_edge.push((v, pa + (pb - pa) * t));
            g.alive[v as usize] = true;
            g.adj[prev as usize].insert(v);
            g.adj[v as usize].insert(prev);
            prev = v;
            added += 1;
        }
        g.adj[prev as usize].insert(b);
        g.adj[b as usize].insert(prev);
    }
    for (v, p) in on_edge {
        pos[v as usize] = p;
    }
    added
}

/// Retraces the tree chains (junction–junction and junction–tip chains that
/// are bridges: no cycle runs through them) along the shrunk surface. The
/// degeneration's flips leave edges between distant vertices, so after
/// branch removal a chain is a few long chords zigzagging across the shape
/// (drawn, a tangle). Each such chain, in decomposition order, is replaced by
/// the shortest path between its ends over the surface edges, measured
/// between shrunk positions (the shrunk surface is curve-like: a limb's
/// cross-sections are at their centroids), through vertices that are not
/// nodes of another chain nor on an earlier new path — when that path is
/// shorter than the chain. The path's vertices become degree-2 nodes, the
/// chain's old interior nodes are pruned. The graph's topology is unchanged
/// (a path replaces a path), so cycle rank and branch structure stay.
/// Returns the number of chains retraced.
pub fn retrace_chains(
    g: &mut Graph,
    pos: &[Vec3],
    radius: &[f64],
    surface_adj: &[Vec<u32>],
) -> usize {
    use std::cmp::Reverse;
    let n = g.adj.len();
    let edges = g.edges();
    let bridge = super::edge_swap::bridges(n, &edges);
    // A chain is a bridge chain when its first edge is a bridge (all its
    // edges then are).
    let is_bridge = |a: u32, b: u32| {
        edges
            .binary_search(&(a.min(b), a.max(b)))
            .is_ok_and(|i| bridge[i])
    };
    let chains: Vec<Vec<u32>> = decompose(g)
        .into_iter()
        .filter(|c| c.len() >= 2 && is_bridge(c[0], c[1]))
        .collect();
    let path_len = |c: &[u32]| -> f64 {
        c.windows(2)
            .map(|w| pos[w[0] as usize].distance(pos[w[1] as usize]))
            .sum()
    };
    let mut used = vec![false; n];
    let mut own = vec![false; n];
    let mut search = Search::new(n);
    let mut done = 0;
    for chain in chains {
        // Still intact: an earlier retrace changed only its own chain and
        // vertices no chain held.
        let (u, v) = (chain[0], chain[chain.len() - 1]);
        // A chain with a chord (an edge longer than its ends' ball
        // diameters: it may cut across the shape) takes any path within 6×
        // its length; any other chain only a shorter one.
        let chord = chain.windows(2).any(|w| {
            let (a, b) = (w[0] as usize, w[1] as usize);
            pos[a].distance(pos[b]) > radius[a] + radius[b]
        });
        let old = path_len(&chain);
        let limit = if chord { 6.0 * old } else { old };
        for &x in &chain[1..chain.len() - 1] {
            own[x as usize] = true;
        }
        search.start(u);
        let pv = pos[v as usize];
        let mut heap = std::collections::BinaryHeap::new();
        heap.push(Reverse((OrdF(pos[u as usize].distance(pv)), OrdF(0.0), u)));
        let mut found = false;
        while let Some(Reverse((_, OrdF(d), x))) = heap.pop() {
            if d > search.dist[x as usize] {
                continue;
            }
            if x == v {
                found = true;
                break;
            }
            for &y in &surface_adj[x as usize] {
                let free = !used[y as usize] && (!g.alive[y as usize] || own[y as usize]);
                if !(y == v || free) {
                    continue;
                }
                let nd = d + pos[x as usize].distance(pos[y as usize]);
                if nd < limit && search.relax(y, nd, x) {
                    heap.push(Reverse((
                        OrdF(nd + pos[y as usize].distance(pv)),
                        OrdF(nd),
                        y,
                    )));
                }
            }
        }
        for &x in &chain[1..chain.len() - 1] {
            own[x as usize] = false;
        }
        let Some(path) = found.then(|| search.path(u, v)).flatten() else {
            continue;
        };
        g.splice(&chain, &path, &mut used);
        done += 1;
    }
    done
}

/// Smooths every chain's interior nodes along the chain: each moves to the
/// mean position of the chain nodes within one ball radius of arc length
/// (its own radius), the chain's ends fixed. The shrunk positions a retraced
/// path runs through jitter across a part's core; this keeps the curve and
/// removes the jitter. Positions of nodes only; the graph is unchanged.
pub fn smooth_chains(g: &Graph, pos: &mut [Vec3], radius: &[f64]) {
    for chain in decompose(g) {
        if chain.len() < 3 {
            continue;
        }
        let p: Vec<Vec3> = chain.iter().map(|&x| pos[x as usize]).collect();
        let mut s = vec![0.0; p.len()];
        for i in 1..p.len() {
            s[i] = s[i - 1] + p[i].distance(p[i - 1]);
        }
        let mut sum = vec![Vec3::ZERO; p.len() + 1];
        for i in 0..p.len() {
            sum[i + 1] = sum[i] + p[i];
        }
        let (mut lo, mut hi) = (0usize, 0usize);
        for i in 1..p.len() - 1 {
            let h = radius[chain[i] as usize];
            while s[lo] < s[i] - h {
                lo += 1;
            }
            hi = hi.max(i);
            while hi + 1 < p.len() && s[hi + 1] <= s[i] + h {
                hi += 1;
            }
            pos[chain[i] as usize] = (sum[hi + 1] - sum[lo]) / (hi + 1 - lo) as f64;
        }
    }
}

/// Distances and predecessors of one shortest-path search over the surface
/// vertices, reset between searches in time proportional to what the last
/// one reached.
struct Search {
    dist: Vec<f64>,
    prev: Vec<u32>,
    touched: Vec<u32>,
}

impl Search {
    fn new(n: usize) -> Search {
        Search {
            dist: vec![f64::INFINITY; n],
            prev: vec![u32::MAX; n],
            touched: Vec::new(),
        }
    }

    /// Forgets the last search and starts one at `u`.
    fn start(&mut self, u: u32) {
        for &t in &self.touched {
            self.dist[t as usize] = f64::INFINITY;
            self.prev[t as usize] = u32::MAX;
        }
        self.touched.clear();
        self.dist[u as usize] = 0.0;
        self.touched.push(u);
    }

    /// Records `y` at distance `nd` through `x` if that is shorter.
    fn relax(&mut self, y: u32, nd: f64, x: u32) -> bool {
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
    fn path(&self, u: u32, v: u32) -> Option<Vec<u32>> {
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

/// Re-embeds long edges along the shrunk surface: an edge `uv` longer than
/// `factor` × the mean of its end radii (a flip chord that may cut across the
/// shape) is replaced by the shortest path from `u` to `v` over the surface
/// edges through pruned vertices only (each used once), which then become
/// degree-2 nodes. The graph's topology is unchanged (a path replaces an
/// edge); an edge without such a path within 6× its length stays. Returns
/// the number of edges re-embedded.
pub fn reembed(
    g: &mut Graph,
    pos: &[Vec3],
    radius: &[f64],
    surface_adj: &[Vec<u32>],
    factor: f64,
) -> usize {
    use std::cmp::Reverse;
    let n = g.adj.len();
    let mut long: Vec<(u32, u32)> = Vec::new();
    for u in 0..n as u32 {
        if !g.alive[u as usize] {
            continue;
        }
        for &v in &g.adj[u as usize] {
            if u < v {
                let l = pos[u as usize].distance(pos[v as usize]);
                if l > factor * 0.5 * (radius[u as usize] + radius[v as usize]) {
                    long.push((u, v));
                }
            }
        }
    }
    long.sort_unstable();
    let mut used = vec![false; n];
    let mut search = Search::new(n);
    let mut done = 0;
    for (u, v) in long {
        let budget = 6.0 * pos[u as usize].distance(pos[v as usize]);
        search.start(u);
        let mut heap = std::collections::BinaryHeap::new();
        heap.push(Reverse((OrdF(0.0), u)));
        let mut found = false;
        while let Some(Reverse((OrdF(d), x))) = heap.pop() {
            if d > search.dist[x as usize] || d > budget {
                continue;
            }
            if x == v {
                found = true;
                break;
            }
            for &y in &surface_adj[x as usize] {
                let ok = y == v || (!g.alive[y as usize] && !used[y as usize]);
                if !ok {
                    continue;
                }
                let nd = d + pos[x as usize].distance(pos[y as usize]);
                if search.relax(y, nd, x) {
                    heap.push(Reverse((OrdF(nd), y)));
                }
            }
        }
        let Some(path) = found.then(|| search.path(u, v)).flatten() else {
            continue;
        };
        if path.len() < 3 {
            continue;
        }
        g.splice(&[u, v], &path, &mut used);
        done += 1;
    }
    done
}

/// Re-embeds the cycle edges whose straight segment shows the wrong loop.
///
/// A swap edge `uv` stands for a path in the solid, and on a cycle of the
/// skeleton its homotopy class matters: the GF(2) cocycle word `edge_word(u,
/// v)` (the words the swaps carry, in the basis the cuts left) says which
/// handles it goes around. Where the shrunk surface has collapsed a whole
/// cross-section to one point (fertility 36 k, README), a cycle can consist
/// of short edges between vertices of one collapsed ring whose words go
/// around the handles: drawn straight, the cycle is a dot. Each edge on a
/// cycle (not a bridge) gets the shortest surface path from `u` to `v`
/// through pruned, unused vertices whose word (the sum of `surface_word`
/// over its edges) equals the edge's — the same loop mod 2 — found by
/// A* over (vertex, word) states. For an edge no longer than the sum
/// of its end balls' radii whose path is more than 3× the segment (a loop
/// the segment does not show), the path replaces the edge, its vertices
/// becoming degree-2 nodes. The graph's topology is unchanged.
/// Skipped when the words have more than 10 live bits (1024 states per
/// vertex). Returns the surface edges added.
pub fn reembed_cycles(
    g: &mut Graph,
    pos: &[Vec3],
    radius: &[f64],
    surface_adj: &[Vec<u32>],
    edge_word: impl Fn(u32, u32) -> u64,
    surface_word: impl Fn(u32, u32) -> u64,
) -> Vec<(u32, u32)> {
    use std::cmp::Reverse;
    let n = g.adj.len();
    let edges = g.edges();
    let bridge = super::edge_swap::bridges(n, &edges);
    // Only edges inside their end balls: a longer edge at least shows where
    // it goes, and [`reembed`] treats long chords.
    let short = |&(u, v): &(u32, u32)| {
        pos[u as usize].distance(pos[v as usize]) <= radius[u as usize] + radius[v as usize]
    };
    let cycle: Vec<(u32, u32)> = (edges.iter().zip(&bridge))
        .filter(|(e, b)| !**b && short(e))
        .map(|(e, _)| *e)
        .collect();
    let mut added = Vec::new();
    if cycle.is_empty() {
        return added;
    }
    // Live bits of all words, compacted to 0..bits.
    let raw: Vec<Vec<u64>> = (surface_adj.iter().enumerate())
        .map(|(x, nb)| nb.iter().map(|&y| surface_word(x as u32, y)).collect())
        .collect();
    let mask = (cycle.iter().map(|&(u, v)| edge_word(u, v)))
        .chain(raw.iter().flatten().copied())
        .fold(0u64, |m, w| m | w);
    let bits = mask.count_ones();
    if bits == 0 || bits > 10 {
        return added;
    }
    let compact = |w: u64| {
        let (mut out, mut m, mut i) = (0usize, mask, 0);
        while m != 0 {
            let j = m.trailing_zeros();
            out |= ((w >> j & 1) as usize) << i;
            m &= m - 1;
            i += 1;
        }
        out
    };
    let layers = 1usize << bits;
    let sw: Vec<Vec<usize>> = (raw.iter())
        .map(|ws| ws.iter().map(|&w| compact(w)).collect())
        .collect();
    let mut used = vec![false; n];
    // (distance, previous state) of the states reached: a map, not
    // n × 2^bits arrays (a genus-10 model of 100 k vertices would need GBs).
    let mut state: rustc_hash::FxHashMap<usize, (f64, usize)> = Default::default();
    let dist = |state: &rustc_hash::FxHashMap<usize, (f64, usize)>, k: usize| {
        state.get(&k).map_or(f64::INFINITY, |e| e.0)
    };
    let mut heap = std::collections::BinaryHeap::new();
    for (u, v) in cycle {
        state.clear();
        let target = v as usize * layers + compact(edge_word(u, v));
        let start = u as usize * layers;
        let pv = pos[v as usize];
        let straight = pos[u as usize].distance(pv);
        state.insert(start, (0.0, usize::MAX));
        // A*: the straight distance to v is a consistent lower bound of the
        // rest, so the target pops with its shortest distance, and a path
        // within 3× the segment (no re-embedding) is found early.
        heap.clear();
        // Most searches that find nothing would visit every reachable state
        // first (fertility 36 k: 13 of 22): once a search has reached
        // `DECIDE` states, reachability is decided by linear algebra (a few
        // ms: it walks the whole component), and the search stops if the
        // target cannot be reached. Most searches end before that (with
        // chord deferral a cycle has many short edges, nearly all with a
        // short path: deciding first took neptune's embedding 0.1 → 0.5 s).
        // The result is the same as deciding first.
        const DECIDE: usize = 4096;
        let allowed = |y: u32| !g.alive[y as usize] && !used[y as usize];
        let mut decided = false;
        heap.push(Reverse((OrdF(straight), OrdF(0.0), start)));
        let mut found = false;
        while let Some(Reverse((_, OrdF(d), st))) = heap.pop() {
            if d > dist(&state, st) {
                continue;
            }
            if !decided && state.len() > DECIDE {
                decided = true;
                if !word_reachable(u, v, target % layers, surface_adj, &sw, allowed) {
                    break;
                }
            }
            if st == target {
                found = true;
                break;
            }
            let (x, w) = (st / layers, st % layers);
            if x == v as usize {
                continue; // v in another word: a path ends at v only once
            }
            for (&y, &wy) in surface_adj[x].iter().zip(&sw[x]) {
                if !(y == v || allowed(y)) {
                    continue;
                }
                let next = y as usize * layers + (w ^ wy);
                let nd = d + pos[x].distance(pos[y as usize]);
                if nd < dist(&state, next) {
                    state.insert(next, (nd, st));
                    let f = nd + pos[y as usize].distance(pv);
                    heap.push(Reverse((OrdF(f), OrdF(nd), next)));
                }
            }
        }
        if !found || dist(&state, target) <= 3.0 * straight {
            continue;
        }
        let mut path = vec![target];
        while let Some(&last) = path.last() {
            let p = state.get(&last).map_or(usize::MAX, |e| e.1);
            if last == start || p == usize::MAX {
                break;
            }
            path.push(p);
        }
        let verts: Vec<u32> = path.iter().map(|&st| (st / layers) as u32).collect();
        // A path through a vertex twice (in two words) cannot be a chain.
        let mut seen = std::collections::HashSet::new();
        if path.last() != Some(&start) || !verts.iter().all(|&x| seen.insert(x)) {
            continue;
        }
        g.splice(&[u, v], &verts, &mut used);
        added.extend(verts.windows(2).map(|w| (w[0], w[1])));
    }
    added
}

/// Whether a walk `u → x₁ → … → v` whose inner vertices are all `allowed`
/// (and `u`, `v` not among them) has the GF(2) word `target` (the sum of
/// the compacted surface words `sw` of its edges) — exactly the states
/// [`reembed_cycles`]' search can reach. Within a connected component K of
/// the allowed vertices, with `φ` the word of the BFS-tree path from a root,
/// the walks between two of its vertices x, z have the words
/// `φ(x) ⊕ φ(z) ⊕ span(cycle words of K)`; a walk enters K from u through
/// some edge and leaves it to v through another (or goes u → v directly).
fn word_reachable(
    u: u32,
    v: u32,
    target: usize,
    surface_adj: &[Vec<u32>],
    sw: &[Vec<usize>],
    allowed: impl Fn(u32) -> bool,
) -> bool {
    let edges = |x: u32| {
        surface_adj[x as usize]
            .iter()
            .copied()
            .zip(sw[x as usize].iter().copied())
    };
    if edges(u).any(|(y, w)| y == v && w == target) {
        return true;
    }
    // Per labelled vertex: (component, φ).
    let mut phi: rustc_hash::FxHashMap<u32, (u32, usize)> = Default::default();
    for (cid, (root, _)) in edges(u).enumerate() {
        let cid = cid as u32;
        if !allowed(root) || phi.contains_key(&root) {
            continue;
        }
        // The component of `root`: tree words and a basis of its cycle words
        // (reduced row echelon by leading bit).
        let mut basis: Vec<usize> = Vec::new();
        let reduce = |basis: &[usize], mut w: usize| {
            for &b in basis {
                w = w.min(w ^ b);
            }
            w
        };
        let mut comp = vec![root];
        phi.insert(root, (cid, 0));
        let mut i = 0;
        while i < comp.len() {
            let x = comp[i];
            i += 1;
            let px = phi[&x].1;
            for (y, w) in edges(x) {
                if !allowed(y) {
                    continue;
                }
                match phi.get(&y) {
                    None => {
                        phi.insert(y, (cid, px ^ w));
                        comp.push(y);
                    }
                    Some(&(_, py)) => {
                        let c = reduce(&basis, px ^ py ^ w);
                        if c != 0 {
                            basis.push(c);
                            basis.sort_unstable_by(|a, b| b.cmp(a));
                        }
                    }
                }
            }
        }
        let in_comp = |y: u32| phi.get(&y).filter(|e| e.0 == cid).map(|e| e.1);
        let entries: Vec<usize> = edges(u)
            .filter_map(|(y, w)| in_comp(y).map(|p| p ^ w))
            .collect();
        let exits: Vec<usize> = edges(v)
            .filter_map(|(x, w)| in_comp(x).map(|p| p ^ w))
            .collect();
        for &e in &entries {
            for &x in &exits {
                if reduce(&basis, target ^ e ^ x) == 0 {
                    return true;
                }
            }
        }
    }
    false
}

/// An f64 with the total order, as a heap key.
#[derive(Clone, Copy, Debug)]
struct OrdF(f64);
crate::order_from_cmp!(OrdF);
impl Ord for OrdF {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}

/// Chains between nodes of degree ≠ 2 (junction–junction, junction–tip);
/// a cycle with no such node is one branch.
pub fn decompose(g: &Graph) -> Vec<Vec<u32>> {
    let n = g.adj.len();
    let mut used: HashSet<(u32, u32)> = HashSet::default();
    let mut out = Vec::new();
    let nb_sorted = |v: u32| -> Vec<u32> {
        let mut x: Vec<u32> = g.adj[v as usize].iter().copied().collect();
        x.sort_unstable();
        x
    };
    for v in 0..n as u32 {
        if !g.alive[v as usize] || g.degree(v) == 2 || g.degree(v) == 0 {
            continue;
        }
        for w in nb_sorted(v) {
            if used.contains(&(v, w)) {
                continue;
            }
            let mut chain = vec![v];
            let (mut prev, mut cur) = (v, w);
            loop {
                used.insert((prev, cur));
                used.insert((cur, prev));
                chain.push(cur);
                if g.degree(cur) != 2 {
                    break;
                }
                let next = g.adj[cur as usize].iter().copied().find(|&x| x != prev);
                match next {
                    Some(x) => {
                        prev = cur;
                        cur = x;
                    }
                    None => break,
                }
            }
            out.push(chain);
        }
    }
    // Pure cycles.
    for v in 0..n as u32 {
        if !g.alive[v as usize] || g.degree(v) != 2 {
            continue;
        }
        let w = nb_sorted(v)[0];
        if used.contains(&(v, w)) {
            continue;
        }
        let mut chain = vec![v];
        let (mut prev, mut cur) = (v, w);
        while cur != v {
            used.insert((prev, cur));
            used.insert((cur, prev));
            chain.push(cur);
            let next = g.adj[cur as usize]
                .iter()
                .copied()
                .find(|&x| x != prev)
                .unwrap_or(v);
            prev = cur;
            cur = next;
        }
        used.insert((prev, cur));
        used.insert((cur, prev));
        chain.push(v);
        out.push(chain);
    }
    out
}

/// The surface-vertex → node map, grown over the surface: every node's own
/// surface vertex seeds its region, and regions grow best offer first — a
/// vertex beside a region is offered to that region's node at the distance
/// from the vertex's shrunk position (`pos`) to the node (`pos` of an alive
/// node is the node). Regions are connected by construction (every vertex
/// joins through a neighbour), and a node on a limb's chain takes the band
/// of surface around it: the shrunk positions of its cross-section ring all
/// lie near it. Each surface component needs an alive node.
pub fn grow_regions(alive: &[bool], pos: &[Vec3], surface_adj: &[Vec<u32>]) -> Vec<u32> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let n = alive.len();
    let mut map = vec![u32::MAX; n];
    let mut heap = BinaryHeap::new();
    let offer = |heap: &mut BinaryHeap<_>, map: &[u32], v: u32, node: u32| {
        let pn = pos[node as usize];
        for &w in &surface_adj[v as usize] {
            if map[w as usize] == u32::MAX {
                heap.push(Reverse((OrdF(pos[w as usize].distance(pn)), w, node)));
            }
        }
    };
    // Seeds first: a node's own vertex is its own, whatever lies at distance 0.
    for v in 0..n as u32 {
        if alive[v as usize] {
            map[v as usize] = v;
        }
    }
    for v in 0..n as u32 {
        if alive[v as usize] {
            offer(&mut heap, &map, v, v);
        }
    }
    while let Some(Reverse((_, v, node))) = heap.pop() {
        if map[v as usize] != u32::MAX {
            continue;
        }
        map[v as usize] = node;
        offer(&mut heap, &map, v, node);
    }
    map
}

/// A uniform grid of cells over a box, each cell listing ids in one
/// compressed (CSR) array: `ids[start[c]..start[c + 1]]`. The cell size is
/// at least the one asked, grown by 1.25× steps until the box needs at most
/// `budget` cells.
struct Cells {
    lo: Vec3,
    cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    ids: Vec<u32>,
}

impl Cells {
    /// The grid over the box from `lo` of extent `ext`, its cells empty.
    fn new(lo: Vec3, ext: Vec3, cell: f64, budget: usize) -> Cells {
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
    fn fill(&mut self, pairs: &[(usize, u32)]) {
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
    fn coord(&self, p: Vec3) -> [usize; 3] {
        [0, 1, 2].map(|i| {
            ((p[i] - self.lo[i]) / self.cell)
                .max(0.0)
                .min((self.dims[i] - 1) as f64) as usize
        })
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// The ids of cells `x0..=x1` of row (y, z), in one slice.
    fn row(&self, y: usize, z: usize, x0: usize, x1: usize) -> &[u32] {
        let (a, b) = (self.index([x0, y, z]), self.index([x1, y, z]));
        &self.ids[self.start[a] as usize..self.start[b + 1] as usize]
    }
}

/// Graph edges by the grid cells met by their boxes inflated by the larger
/// ball radius of their ends: every point within that radius of an edge lies
/// in a cell that lists it. Cells of the median inflation (at most eight per
/// edge overall); an edge that would meet over 512 cells is listed apart.
struct EdgeGrid {
    cells: Cells,
    big: Vec<u32>,
}

impl EdgeGrid {
    fn new(edges: &[(u32, u32)], pos: &[Vec3], radius: &[f64]) -> EdgeGrid {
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
    fn candidates(&self, p: Vec3) -> impl Iterator<Item = u32> + '_ {
        let [x, y, z] = self.cells.coord(p);
        self.cells.row(y, z, x, x).iter().chain(&self.big).copied()
    }
}

/// A uniform grid of node centres for "is p inside some node's ball"
/// queries, searched shell by shell outwards from `p`: nearly every query
/// is answered by a node a few cells away. Cells of a quarter of the median
/// radius (at most 32 per node). The shells reach the 95th-percentile
/// radius; the larger balls are then checked one by one.
struct Grid {
    cells: Cells,
    /// Radius reached by the shell search (95th percentile).
    r_max: f64,
    /// Nodes with a larger radius.
    big: Vec<u32>,
}

impl Grid {
    fn new(pos: &[Vec3], radius: &[f64]) -> Grid {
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
    fn any_covering(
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

    /// Cycle rank and component count of the live graph.
    fn rank_and_components(g: &Graph) -> (usize, usize) {
        let edges = g.edges();
        let nodes: Vec<u32> = (0..g.adj.len() as u32)
            .filter(|&v| g.alive[v as usize])
            .collect();
        let mut parent: Vec<u32> = (0..g.adj.len() as u32).collect();
        fn find(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                x = p[x as usize];
            }
            x
        }
        for &(a, b) in &edges {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            parent[ra as usize] = rb;
        }
        let comps = nodes.iter().filter(|&&v| find(&mut parent, v) == v).count();
        (edges.len() + comps - nodes.len(), comps)
    }

    #[test]
    fn close_junctions_merge_and_cycles_stay() {
        // Two junctions 0.1 apart (ball radius 1), each with two arms 5
        // long, and a loop through both: a 3-node cycle a–x–b–a would become
        // a double edge, so that chain stays; the short direct chain a–m–b
        // (through a middle node) is contracted only when nothing else joins
        // a and b in one or two edges.
        let pos = vec![
            Vec3::new(0.0, 0.0, 0.0),  // 0: a
            Vec3::new(0.05, 0.0, 0.0), // 1: m, between a and b
            Vec3::new(0.1, 0.0, 0.0),  // 2: b
            Vec3::new(-5.0, 1.0, 0.0), // 3: arm of a
            Vec3::new(-5.0, -1.0, 0.0),
            Vec3::new(5.0, 1.0, 0.0), // 5: arm of b
            Vec3::new(5.0, -1.0, 0.0),
        ];
        let mut radius = vec![1.0; pos.len()];
        radius[2] = 1.5; // b kept
        let edges = [(0, 1), (1, 2), (0, 3), (0, 4), (2, 5), (2, 6)];
        let mut g = Graph::new(pos.len(), &edges);
        let added = merge_close_junctions(&mut g, &pos, &radius, 0.2);
        assert!(
            !g.alive[0] && !g.alive[1] && g.alive[2],
            "a and m merged into b"
        );
        assert_eq!(g.degree(2), 4);
        let mut added = added;
        added.sort_unstable();
        assert_eq!(added, vec![(2, 3), (2, 4)]);
        assert_eq!(rank_and_components(&g), (0, 1));
        // Far apart (2.0 > 0.2 · 1.5): nothing merges.
        let mut far = pos.clone();
        far[1].x = 1.0;
        far[2].x = 2.0;
        let mut g = Graph::new(pos.len(), &edges);
        assert!(merge_close_junctions(&mut g, &far, &radius, 0.2).is_empty());
        // A common neighbour (3 is joined to b too): a and b on a triangle
        // a–3–b would collapse to a double edge, so nothing merges.
        let with_cycle = [(0, 1), (1, 2), (0, 3), (0, 4), (2, 5), (2, 6), (3, 2)];
        let mut g = Graph::new(pos.len(), &with_cycle);
        assert!(merge_close_junctions(&mut g, &pos, &radius, 0.2).is_empty());
        assert_eq!(rank_and_components(&g), (1, 1));
        // A longer cycle through both: the merge keeps it.
        let mut pos2 = pos.clone();
        pos2.push(Vec3::new(0.0, 3.0, 0.0)); // 7
        pos2.push(Vec3::new(0.1, 3.0, 0.0)); // 8
        radius.extend([1.0, 1.0]);
        let longer = [
            (0, 1),
            (1, 2),
            (0, 3),
            (0, 4),
            (2, 5),
            (2, 6),
            (0, 7),
            (7, 8),
            (8, 2),
        ];
        let mut g = Graph::new(pos2.len(), &longer);
        merge_close_junctions(&mut g, &pos2, &radius, 0.2);
        assert!(!g.alive[0] && g.degree(2) == 6, "merged");
        assert_eq!(rank_and_components(&g), (1, 1), "the cycle stays");
    }

    fn random_points(n: usize, seed: u64) -> (Vec<Vec3>, Vec<f64>) {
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
    fn ball_grid_answers_as_brute_force() {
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
    fn edge_grid_candidates_hold_every_near_edge() {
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

    /// A tube of 13 rings: nodes on every third ring, every shrunk position
    /// on the axis. Each ring goes whole to the node at the nearest level —
    /// a band, though the node's own vertex is on one side of it.
    #[test]
    fn regions_grow_as_bands_around_the_chain() {
        let (m, rings) = (8u32, 13u32);
        let id = |r: u32, k: u32| r * m + k % m;
        let mut adj = vec![Vec::new(); (m * rings) as usize];
        let mut link = |a: u32, b: u32| {
            adj[a as usize].push(b);
            adj[b as usize].push(a);
        };
        for r in 0..rings {
            for k in 0..m {
                link(id(r, k), id(r, k + 1));
                if r + 1 < rings {
                    link(id(r, k), id(r + 1, k));
                    link(id(r, k), id(r + 1, k + 1));
                }
            }
        }
        let pos: Vec<Vec3> = (0..m * rings)
            .map(|v| Vec3::new(0.0, 0.0, (v / m) as f64))
            .collect();
        let alive: Vec<bool> = (0..m * rings)
            .map(|v| v % m == 0 && (v / m) % 3 == 0)
            .collect();
        let map = grow_regions(&alive, &pos, &adj);
        for v in 0..m * rings {
            let level = ((v / m) as f64 / 3.0).round() as u32 * 3;
            assert_eq!(map[v as usize], id(level, 0), "vertex {v}");
        }
    }

    /// Per node the MSP of a round section of the given radius, and no slice
    /// deviation.
    fn round_sections(radius: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let msp = radius.iter().map(|r| std::f64::consts::TAU * r).collect();
        (msp, vec![0.0; radius.len()])
    }

    /// Eq. 5.6's inputs with `r_M = 1`.
    fn unit_salience<'a>(
        pos: &'a [Vec3],
        radius: &'a [f64],
        sections: &'a (Vec<f64>, Vec<f64>),
    ) -> Salience<'a> {
        Salience {
            pos,
            radius,
            msp: &sections.0,
            dev: &sections.1,
            scale: 1.0,
        }
    }

    /// A thick trunk (low Eq. 5.6 salience) ending at a junction with two
    /// thin, salient branches: the trunk is a tip chain below the threshold,
    /// but it stands for most of the vertices, so it stays.
    #[test]
    fn the_trunk_is_never_pruned() {
        let mut pos = Vec::new();
        let mut radius = Vec::new();
        let mut edges = Vec::new();
        // Trunk: nodes 0..60 along −x, r = 3; node 60 is the junction.
        for i in 0..=60u32 {
            pos.push(Vec3::new(i as f64 - 60.0, 0.0, 0.0));
            radius.push(if i == 60 { 0.5 } else { 3.0 });
            if i > 0 {
                edges.push((i - 1, i));
            }
        }
        // Two thin branches of 5 nodes along ±y, r = 0.5.
        for side in [1.0, -1.0] {
            let mut prev = 60u32;
            for k in 1..=5 {
                let id = pos.len() as u32;
                pos.push(Vec3::new(0.0, side * k as f64, 0.0));
                radius.push(0.5);
                edges.push((prev, id));
                prev = id;
            }
        }
        let sections = round_sections(&radius);
        let sal = unit_salience(&pos, &radius, &sections);
        let trunk: Vec<u32> = (0..60).collect();
        let branch: Vec<u32> = (61..66).collect();
        let (st, sb) = (sal.of_chain(&trunk, 60), sal.of_chain(&branch, 60));
        assert!(st < 50.0 && sb > 50.0, "salience trunk {st}, branch {sb}");
        let mut g = Graph::new(pos.len(), &edges);
        prune(&mut g, &sal, Cut::Salience(50.0), None);
        assert!(g.alive.iter().all(|&a| a), "every node kept");
        // Above the branches' salience too: one branch goes (the rest is a
        // path, nothing more to prune), the trunk stays.
        let mut g = Graph::new(pos.len(), &edges);
        prune(&mut g, &sal, Cut::Salience(10.0 * sb), None);
        assert!(trunk.iter().all(|&v| g.alive[v as usize]));
        assert_eq!(g.alive.iter().filter(|&&a| a).count(), 66);
    }

    /// A junction (node 0, radius 0.5) with straight arms, each `(direction,
    /// nodes, radius)` a chain of unit steps: positions, radii, edges and
    /// each arm's nodes tip first (as [`Salience::of_chain`] takes them).
    #[allow(clippy::type_complexity)]
    fn star(arms: &[(Vec3, u32, f64)]) -> (Vec<Vec3>, Vec<f64>, Vec<(u32, u32)>, Vec<Vec<u32>>) {
        let mut pos = vec![Vec3::ZERO];
        let mut radius = vec![0.5];
        let mut edges = Vec::new();
        let mut chains = Vec::new();
        for &(dir, len, r) in arms {
            let mut chain = Vec::new();
            let mut prev = 0u32;
            for k in 1..=len {
                let id = pos.len() as u32;
                pos.push(dir * k as f64);
                radius.push(r);
                edges.push((prev, id));
                chain.push(id);
                prev = id;
            }
            chain.reverse();
            chains.push(chain);
        }
        (pos, radius, edges, chains)
    }

    /// [`star`] with `n` arms of 8 nodes evenly spread in the plane, arm `i`
    /// of radius 0.4 + 0.1 i: thinner arms first, so more salient first.
    #[allow(clippy::type_complexity)]
    fn fan(n: u32) -> (Vec<Vec3>, Vec<f64>, Vec<(u32, u32)>, Vec<Vec<u32>>) {
        let spec: Vec<(Vec3, u32, f64)> = (0..n)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / n as f64;
                (Vec3::new(a.cos(), a.sin(), 0.0), 8, 0.4 + 0.1 * i as f64)
            })
            .collect();
        star(&spec)
    }

    /// A thick chain standing for 45 % of the nodes, below the threshold,
    /// with two thin, salient ones at its junction: more than
    /// [`TRUNK_SHARE`], so it is the trunk and stays (a half, the old share,
    /// removed it — lion-06's rear body).
    #[test]
    fn a_chain_of_two_fifths_of_the_shape_is_the_trunk() {
        let (pos, radius, edges, chains) = star(&[
            (Vec3::new(-1.0, 0.0, 0.0), 45, 3.0),
            (Vec3::new(0.0, 1.0, 0.0), 27, 0.5),
            (Vec3::new(0.0, -1.0, 0.0), 27, 0.5),
        ]);
        assert_eq!(pos.len(), 100);
        let sections = round_sections(&radius);
        let sal = unit_salience(&pos, &radius, &sections);
        let (st, sb) = (sal.of_chain(&chains[0], 0), sal.of_chain(&chains[1], 0));
        assert!(10.0 * st < sb, "salience trunk {st}, branch {sb}");
        let mut g = Graph::new(pos.len(), &edges);
        prune(&mut g, &sal, Cut::Salience((st * sb).sqrt()), None);
        assert!(g.alive.iter().all(|&a| a), "every node kept");
    }

    /// Five arms of one length from a junction, thinner arms more salient:
    /// a tip count keeps the thinnest arms — the same nodes as a threshold
    /// between the saliences of the last arm kept and the first removed — and
    /// a count above the arms removes nothing; the last two arms are a path
    /// and stay whatever the count.
    #[test]
    fn a_tip_count_removes_the_least_salient_arms_as_a_threshold_would() {
        let (pos, radius, edges, arms) = fan(5);
        let sections = round_sections(&radius);
        let sal = unit_salience(&pos, &radius, &sections);
        let s: Vec<f64> = arms.iter().map(|a| sal.of_chain(a, 0)).collect();
        assert!(s.windows(2).all(|w| w[0] > w[1]), "saliences {s:?}");
        let kept = |cut: Cut| {
            let mut g = Graph::new(pos.len(), &edges);
            prune(&mut g, &sal, cut, None);
            g.alive
        };
        let arm_kept =
            |alive: &[bool]| -> Vec<bool> { arms.iter().map(|a| alive[a[0] as usize]).collect() };
        for k in 3..=5 {
            let by_count = kept(Cut::Tips(k));
            let want: Vec<bool> = (0..5).map(|i| i < k).collect();
            assert_eq!(arm_kept(&by_count), want, "{k} tips");
            let t = if k == 5 {
                0.5 * s[4]
            } else {
                0.5 * (s[k - 1] + s[k])
            };
            assert_eq!(by_count, kept(Cut::Salience(t)), "{k} tips vs salience {t}");
        }
        assert!(kept(Cut::Tips(9)).iter().all(|&a| a), "more tips than arms");
        for k in [1, 2] {
            let alive = kept(Cut::Tips(k));
            assert_eq!(
                arm_kept(&alive),
                vec![true, true, false, false, false],
                "{k} tips"
            );
        }
    }

    /// Six arms from a junction: two limbs of two arms each (parts 7 and 9),
    /// one limb of one arm (part 8, the least salient arm of all), one arm
    /// in the body. Each limb keeps its most salient arm, whatever the
    /// values: the lone arm of part 8 stays, the body's arm goes.
    #[test]
    fn one_branch_is_kept_per_limb() {
        let (pos, radius, edges, arms) = fan(6);
        let sections = round_sections(&radius);
        let sal = unit_salience(&pos, &radius, &sections);
        let s: Vec<f64> = arms.iter().map(|a| sal.of_chain(a, 0)).collect();
        assert!(s.windows(2).all(|w| w[0] > w[1]), "saliences {s:?}");
        // Arms 0, 3 → part 7; 1, 4 → part 9; 5 → part 8; 2 → the body.
        let of_arm = [7, 9, CORE, 7, 9, 8];
        let mut part = vec![CORE; pos.len()];
        for (a, chain) in arms.iter().enumerate() {
            for &v in chain {
                part[v as usize] = of_arm[a];
            }
        }
        let mut g = Graph::new(pos.len(), &edges);
        prune(&mut g, &sal, Cut::Parts(&part), None);
        let kept: Vec<bool> = arms.iter().map(|a| g.alive[a[0] as usize]).collect();
        assert_eq!(kept, vec![true, true, false, false, false, true]);
        // A threshold between the arms' saliences keeps the thin arms instead.
        let mut g = Graph::new(pos.len(), &edges);
        prune(&mut g, &sal, Cut::Salience(0.5 * (s[2] + s[3])), None);
        let kept: Vec<bool> = arms.iter().map(|a| g.alive[a[0] as usize]).collect();
        assert_eq!(kept, vec![true, true, true, false, false, false]);
    }

    /// A tail curled back over the body: its tip lies in a body node's ball
    /// (a redundant strand by the balls alone), but far from it along the
    /// surface, so with the surface it stays; with a surface shortcut from
    /// the tip to that node it goes again.
    #[test]
    fn a_strand_is_redundant_only_if_near_along_the_surface() {
        let (mut pos, mut radius, mut edges) = (Vec::new(), Vec::new(), Vec::new());
        // Body: nodes 0..=20 along x from −20 to 0, r = 12; node 20 (r 0.5)
        // is the junction.
        for i in 0..=20u32 {
            pos.push(Vec3::new(i as f64 - 20.0, 0.0, 0.0));
            radius.push(if i == 20 { 0.5 } else { 12.0 });
            if i > 0 {
                edges.push((i - 1, i));
            }
        }
        let mut chain_from = |pts: &[Vec3]| {
            let mut prev = 20u32;
            let mut ids = Vec::new();
            for &p in pts {
                let id = pos.len() as u32;
                pos.push(p);
                radius.push(0.5);
                edges.push((prev, id));
                prev = id;
                ids.push(id);
            }
            ids
        };
        // The tail: up 4 nodes, then back over the body 8 nodes; 12 nodes.
        let tail_pts: Vec<Vec3> = (1..=4)
            .map(|k| Vec3::new(0.0, 2.0 * k as f64, 0.0))
            .chain((1..=8).map(|k| Vec3::new(-1.5 * k as f64, 8.0, 0.0)))
            .collect();
        let tail = chain_from(&tail_pts);
        // A leg, so that node 20 is a junction.
        let leg_pts: Vec<Vec3> = (1..=4)
            .map(|k| Vec3::new(0.0, -3.0 * k as f64, 0.0))
            .collect();
        chain_from(&leg_pts);
        assert!(tail.len() > SHORT_STRAND);
        let tip = *tail.last().unwrap();
        assert!(
            pos[tip as usize].distance(pos[0]) < radius[0],
            "the tip lies in node 0's ball"
        );
        let sections = round_sections(&radius);
        let sal = unit_salience(&pos, &radius, &sections);
        let tail_alive = |g: &Graph| tail.iter().all(|&v| g.alive[v as usize]);
        // The balls alone: redundant.
        let mut g = Graph::new(pos.len(), &edges);
        prune(&mut g, &sal, Cut::Salience(1e-12), None);
        assert!(
            tail.iter().all(|&v| !g.alive[v as usize]),
            "dropped by the balls alone"
        );
        // The surface along the skeleton (each node its own vertex): the tip is
        // 24 + 20 away from node 0 along it, 11.3 straight.
        let mut adj = vec![Vec::new(); pos.len()];
        for &(a, b) in &edges {
            adj[a as usize].push(b);
            adj[b as usize].push(a);
        }
        let surface = SurfaceGraph {
            adj: &adj,
            pos: &pos,
        };
        let mut g = Graph::new(pos.len(), &edges);
        prune(&mut g, &sal, Cut::Salience(1e-12), Some(surface));
        assert!(tail_alive(&g), "kept: far along the surface");
        // A surface shortcut from the tip to node 0: redundant again.
        adj[tip as usize].push(0);
        adj[0].push(tip);
        let surface = SurfaceGraph {
            adj: &adj,
            pos: &pos,
        };
        let mut g = Graph::new(pos.len(), &edges);
        prune(&mut g, &sal, Cut::Salience(1e-12), Some(surface));
        assert!(!tail_alive(&g), "dropped: near along the surface");
    }

    /// Surface nearness on a U: its two ends are close in space only.
    #[test]
    fn surface_reach_tells_the_ends_of_a_u_apart() {
        // A U of 11 vertices: 0 and 10 are 2 apart in space, 20 along the path.
        let pos: Vec<Vec3> = (0..=10)
            .map(|i| match i {
                0..=4 => Vec3::new(0.0, i as f64 * 2.0, 0.0),
                5 => Vec3::new(1.0, 9.0, 0.0),
                _ => Vec3::new(2.0, (10 - i) as f64 * 2.0, 0.0),
            })
            .collect();
        let mut adj = vec![Vec::new(); pos.len()];
        for i in 0..10u32 {
            adj[i as usize].push(i + 1);
            adj[i as usize + 1].push(i);
        }
        let mut r = SurfaceReach::new(SurfaceGraph {
            adj: &adj,
            pos: &pos,
        });
        assert!(!r.near(0, 10), "2 apart, 20 along the surface");
        assert!(r.near(0, 1) && r.near(0, 2), "along a straight run");
        assert!(r.near(10, 9) && !r.near(10, 0));
        assert!(r.near(3, 3), "a vertex is near itself");
    }

    /// The states a search over (vertex, word) reaches from (u, 0), by
    /// breadth-first search in the product graph: the reference for
    /// [`word_reachable`].
    fn reachable_by_search(
        u: u32,
        v: u32,
        target: usize,
        adj: &[Vec<u32>],
        sw: &[Vec<usize>],
        allowed: &[bool],
        layers: usize,
    ) -> bool {
        let mut seen = vec![false; adj.len() * layers];
        let mut queue = vec![(u, 0usize)];
        seen[u as usize * layers] = true;
        while let Some((x, w)) = queue.pop() {
            if x == v {
                if w == target {
                    return true;
                }
                continue;
            }
            for (&y, &wy) in adj[x as usize].iter().zip(&sw[x as usize]) {
                if y != v && !allowed[y as usize] {
                    continue;
                }
                let s = y as usize * layers + (w ^ wy);
                if !seen[s] {
                    seen[s] = true;
                    queue.push((y, w ^ wy));
                }
            }
        }
        false
    }

    #[test]
    fn word_reachability_equals_the_product_graph_search() {
        let mut raw = crate::xorshift(0x9e37_79b9_7f4a_7c15);
        let mut rnd = move |m: u64| raw() % m;
        let (mut yes, mut no) = (0, 0);
        for _ in 0..400 {
            let n = 4 + rnd(14) as usize;
            let bits = 1 + rnd(4) as u32;
            let layers = 1usize << bits;
            // A random undirected graph with symmetric words.
            let mut adj = vec![Vec::new(); n];
            let mut sw = vec![Vec::new(); n];
            for a in 0..n as u32 {
                for b in a + 1..n as u32 {
                    if rnd(100) < 25 {
                        let w = if rnd(3) == 0 {
                            rnd(layers as u64) as usize
                        } else {
                            0
                        };
                        adj[a as usize].push(b);
                        sw[a as usize].push(w);
                        adj[b as usize].push(a);
                        sw[b as usize].push(w);
                    }
                }
            }
            let allowed: Vec<bool> = (0..n).map(|i| i >= 2 && rnd(5) != 0).collect();
            for target in 0..layers {
                let want = reachable_by_search(0, 1, target, &adj, &sw, &allowed, layers);
                let got = word_reachable(0, 1, target, &adj, &sw, |y| allowed[y as usize]);
                assert_eq!(
                    got, want,
                    "n {n}, target {target}: {adj:?} {sw:?} {allowed:?}"
                );
                if want {
                    yes += 1;
                } else {
                    no += 1;
                }
            }
        }
        assert!(yes > 100 && no > 100, "{yes} reachable, {no} not");
    }
}
