//! The skeleton graph, branch removal by salience (Eq. 5.6), junction merging
//! and the branch decomposition.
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

use super::grid::Grid;
use super::paths::{OrdF, Search};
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
    pub(super) fn splice(&mut self, old: &[u32], new: &[u32], used: &mut [bool]) {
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
/// [`super::mapping::grow_regions`].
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
}
