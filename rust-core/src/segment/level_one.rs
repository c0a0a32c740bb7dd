//! Level 1 rebuilt from the finest level (METHOD.md §2): the finest parts
//! merged below a large thickness step with the tips kept
//! ([`Params::coarse_step`]), patches of the body joined to it, then read as
//! the body and its limbs ([`Params::core_and_limbs`]); or, with detection,
//! made from a finer run and the levels below cut by it and cleaned.

use super::{cleanup, intersect, part_tree, salience, Field, Params, Segmentation};
use crate::mesh::{Mesh, Topology, NONE};
use crate::msp;
use std::collections::HashMap;

/// [`Params::coarse_step`]: level 1 = the finest level's parts merged below
/// the thickness step (all but the tips, [`merge_all_but_tips`]); then
/// [`Params::core_and_limbs`]; each level between = its parts intersected
/// with the new level 1 (connected pieces). Nesting is kept: the new level 1
/// is a union of finest parts, so every finer level refines it. With
/// `detect` (the finest level at [`Params::coarse_area_fraction`]) level 1 is
/// made from that instead, and every finer level is cut by the level above
/// it and cleaned inside its parts ([`clean_within`]), top-down, so they nest.
pub(super) fn coarsen_first_level(
    mesh: &Mesh,
    topo: &Topology,
    field: &Field,
    seg: Segmentation,
    params: &Params,
    detect: Option<&[u32]>,
) -> Segmentation {
    let n = seg.levels.len();
    if n < 2 || (params.coarse_step <= 0.0 && !params.core_and_limbs) {
        return seg;
    }
    let step = params.coarse_step;
    let coarse = if step > 0.0 {
        merge_all_but_tips(topo, field, detect.unwrap_or(&seg.levels[n - 1]), step)
    } else {
        seg.levels[0].clone()
    };
    let coarse = if params.core_and_limbs {
        let limbs = merge_patches(mesh, topo, field, &coarse, params.slices);
        core_and_limbs(mesh, topo, field, &limbs, params.slices)
    } else {
        coarse
    };
    let coarse = match detect {
        Some(_) => {
            let snapped = snap_small_pieces(field, &coarse, &seg.levels[n - 1]);
            // Snapping can leave crumbs of a part: cleaned as a split is.
            clean_within(mesh, topo, field, params, &vec![0; snapped.len()], &snapped)
        }
        None => coarse,
    };
    let mut levels = vec![coarse.clone()];
    if detect.is_some() {
        // Level 1's boundaries are new to the finer levels: each is cut by
        // the level above and cleaned inside each of its parts (small pieces
        // and strips join a piece of the same part), top-down, so they nest.
        for l in &seg.levels[1..] {
            let above = levels.last().expect("level 1");
            let cut = intersect(topo, above, l);
            levels.push(clean_within(mesh, topo, field, params, above, &cut));
        }
    } else {
        for l in &seg.levels[1..n - 1] {
            levels.push(intersect(topo, &coarse, l));
        }
        levels.push(seg.levels[n - 1].clone());
    }
    let tree = part_tree(&levels, field);
    Segmentation { levels, tree }
}

/// Level 1 found on another hierarchy cuts finest parts in pieces: a piece
/// smaller than [`SNAP_PIECE`] of the area takes the level-1 label of the
/// largest piece of its finest part, so that level 1 adds no small parts to
/// the finest level. A level-1 label may then lie in several pieces: the
/// caller's [`clean_within`] makes them parts.
pub(super) fn snap_small_pieces(field: &Field, coarse: &[u32], finest: &[u32]) -> Vec<u32> {
    let min_area = SNAP_PIECE * field.total_area;
    let mut area: HashMap<(u32, u32), f64> = HashMap::new();
    for f in 0..coarse.len() {
        *area.entry((finest[f], coarse[f])).or_insert(0.0) += field.area[f];
    }
    let mut dominant: HashMap<u32, (f64, u32)> = HashMap::new();
    for (&(p, c), &a) in &area {
        let e = dominant.entry(p).or_insert((a, c));
        if a > e.0 || (a == e.0 && c < e.1) {
            *e = (a, c);
        }
    }
    (0..coarse.len())
        .map(|f| {
            let (p, c) = (finest[f], coarse[f]);
            if area[&(p, c)] < min_area {
                dominant[&p].1
            } else {
                c
            }
        })
        .collect()
}

/// Level 1's boundaries are found at [`Params::coarse_area_fraction`] and at
/// this much more (README: the TOSCA cat's turned head, 9 → 10 of 10 poses
/// at the reference's count; benchmark 1 − RI 0.134 → 0.129), besides the
/// finest level's own (the sitting Sumner cat-09's hind legs).
pub(super) const DETECT_SECOND: f64 = 0.05;

/// See [`snap_small_pieces`]. On the benchmark 0.01 left one model (glasses
/// 44) at 10 parts against its humans' 4.9; 0.015 and 0.02 none (README).
pub(super) const SNAP_PIECE: f64 = 0.02;

/// `labels` (a refinement of `above`) cleaned inside each part of `above`
/// as a split is ([`cleanup::clean_labels`], [`cleanup::merge_slivers`]).
pub(super) fn clean_within(
    mesh: &Mesh,
    topo: &Topology,
    field: &Field,
    params: &Params,
    above: &[u32],
    labels: &[u32],
) -> Vec<u32> {
    let k = above.iter().map(|&l| l as usize + 1).max().unwrap_or(0);
    let min_area = params.min_part * field.total_area;
    let mut out = vec![0u32; labels.len()];
    let mut base = 0;
    for part in 0..k as u32 {
        let mask: Vec<bool> = above.iter().map(|&l| l == part).collect();
        let clean = cleanup::clean_labels(topo, field, &mask, labels, min_area);
        let clean = cleanup::merge_slivers(
            mesh,
            topo,
            field,
            &mask,
            &clean,
            params.min_part_width * field.mean_edge,
        );
        let mut top = 0;
        for f in 0..labels.len() {
            if mask[f] {
                out[f] = base + clean[f];
                top = top.max(clean[f] + 1);
            }
        }
        base += top;
    }
    // Dense labels, in order of first face.
    let mut identity: Vec<u32> = (0..base).collect();
    salience::relabel(&vec![true; out.len()], &out, &mut identity)
}

/// The labels adjacent to each label (across a mesh edge), `k` labels.
pub(super) fn part_adjacency(topo: &Topology, labels: &[u32], k: usize) -> Vec<Vec<u32>> {
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); k];
    for (f, &a) in labels.iter().enumerate() {
        for &g in &topo.face_neighbors[f] {
            if g != NONE {
                let b = labels[g as usize];
                if b != a && !adj[a as usize].contains(&b) {
                    adj[a as usize].push(b);
                }
            }
        }
    }
    adj
}

/// The part graph of a labelling: per part its area, its bulk Σ area · MSP
/// and its neighbours.
pub(super) struct PartGraph {
    area: Vec<f64>,
    msp: Vec<f64>,
    adj: Vec<Vec<u32>>,
}

impl PartGraph {
    pub(super) fn new(topo: &Topology, field: &Field, labels: &[u32]) -> Self {
        let k = labels.iter().map(|&l| l as usize + 1).max().unwrap_or(0);
        let salience::PartSums { area, msp, .. } =
            salience::part_sums(topo, field, &vec![true; labels.len()], labels, k);
        let adj = part_adjacency(topo, labels, k);
        PartGraph { area, msp, adj }
    }

    fn len(&self) -> usize {
        self.adj.len()
    }

    /// The part's RMSP (area-weighted mean MSP).
    fn rmsp(&self, p: usize) -> f64 {
        salience::rmsp_of(self.msp[p], self.area[p])
    }

    /// The bulkiest of `parts` (largest Σ area · MSP, ties to the lowest).
    fn bulkiest(&self, parts: impl Iterator<Item = usize>) -> Option<usize> {
        parts.max_by(|&x, &y| self.msp[x].total_cmp(&self.msp[y]).then(y.cmp(&x)))
    }
}

/// The boundary loops of each of the `k` parts — connected pieces (through
/// shared vertices) of the mesh edges between the part and others — each as
/// the sorted labels across it, loops in order of their smallest vertex.
pub(super) fn boundary_loops(topo: &Topology, labels: &[u32], k: usize) -> Vec<Vec<Vec<u32>>> {
    // Union-find over (part, vertex) for the boundary vertices of all parts.
    let mut node: HashMap<(u32, u32), u32> = HashMap::new();
    let mut parent: Vec<u32> = Vec::new();
    let mut across: Vec<(u32, u32)> = Vec::new();
    let mut id = |key: (u32, u32), parent: &mut Vec<u32>| {
        *node.entry(key).or_insert_with(|| {
            parent.push(parent.len() as u32);
            parent.len() as u32 - 1
        })
    };
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        let &[f, g] = topo.edge_faces(e) else {
            continue;
        };
        let (lf, lg) = (labels[f as usize], labels[g as usize]);
        if lf == lg {
            continue;
        }
        for (l, other) in [(lf, lg), (lg, lf)] {
            let x = id((l, a), &mut parent);
            let y = id((l, b), &mut parent);
            let (rx, ry) = (
                salience::find(&mut parent, x),
                salience::find(&mut parent, y),
            );
            if rx != ry {
                parent[rx.max(ry) as usize] = rx.min(ry);
            }
            across.push((x, other));
        }
    }
    let mut keys: Vec<((u32, u32), u32)> = node.into_iter().collect();
    keys.sort_unstable();
    let mut slot: HashMap<u32, (u32, usize)> = HashMap::new();
    let mut loops: Vec<Vec<Vec<u32>>> = vec![Vec::new(); k];
    for ((l, _), x) in keys {
        let r = salience::find(&mut parent, x);
        slot.entry(r).or_insert_with(|| {
            loops[l as usize].push(Vec::new());
            (l, loops[l as usize].len() - 1)
        });
    }
    for (x, other) in across {
        let (l, i) = slot[&salience::find(&mut parent, x)];
        let lp = &mut loops[l as usize][i];
        if let Err(at) = lp.binary_search(&other) {
            lp.insert(at, other);
        }
    }
    loops
}

/// Limbs in the part graph: a part with one neighbour (a head, a paw, a
/// tail), and then, repeatedly, a cluster — the parts that are no limbs
/// joined across boundaries with a thickness step under [`LIMB_STEP`] (a
/// torso cut into its front and back) — whose boundary loops but one lead
/// to limbs only and which is at least [`LIMB_STEP`] thinner than the other
/// clusters across that one loop (a head bordered by two parts of the body,
/// an arm's upper half with its forearm, a centaur's human torso with its
/// head and arms). The bulkiest part's cluster is never a limb.
pub(super) fn limb_parts(topo: &Topology, labels: &[u32], g: &PartGraph) -> Vec<bool> {
    let (k, area, msp, adj) = (g.len(), &g.area, &g.msp, &g.adj);
    let rm = |q: usize| g.rmsp(q);
    let bulkiest = g.bulkiest(0..k);
    let mut limb: Vec<bool> = (0..k).map(|p| adj[p].len() == 1).collect();
    if let Some(b) = bulkiest {
        limb[b] = false;
    }
    loop {
        // Clusters of the parts that are no limbs.
        let mut parent: Vec<u32> = (0..k as u32).collect();
        for p in (0..k).filter(|&p| !limb[p]) {
            for &q in &adj[p] {
                let q = q as usize;
                if !limb[q] && (rm(p) - rm(q)).abs() < LIMB_STEP * rm(p).max(rm(q)) {
                    let (a, b) = (
                        salience::find(&mut parent, p as u32),
                        salience::find(&mut parent, q as u32),
                    );
                    parent[a.max(b) as usize] = a.min(b);
                }
            }
        }
        let cluster: Vec<u32> = (0..k as u32)
            .map(|p| salience::find(&mut parent, p))
            .collect();
        let of_face: Vec<u32> = labels.iter().map(|&l| cluster[l as usize]).collect();
        let loops = boundary_loops(topo, &of_face, k);
        let (mut ca, mut cm) = (vec![0.0; k], vec![0.0; k]);
        for p in 0..k {
            ca[cluster[p] as usize] += area[p];
            cm[cluster[p] as usize] += msp[p];
        }
        let is_limb = |c: u32| limb[c as usize];
        let keep = bulkiest.map(|b| cluster[b]);
        let mut peeled = Vec::new();
        for c in (0..k).filter(|&c| cluster[c] == c as u32 && !limb[c] && Some(c as u32) != keep) {
            let mut open = loops[c].iter().filter(|lp| lp.iter().any(|&q| !is_limb(q)));
            let (Some(attach), None) = (open.next(), open.next()) else {
                continue;
            };
            let (a, m) = attach
                .iter()
                .filter(|&&q| !is_limb(q))
                .fold((0.0, 0.0), |(a, m), &q| {
                    (a + ca[q as usize], m + cm[q as usize])
                });
            let thin =
                salience::rmsp_of(cm[c], ca[c]) <= (1.0 - LIMB_STEP) * salience::rmsp_of(m, a);
            if thin {
                peeled.push(c as u32);
            }
        }
        if peeled.is_empty() {
            return limb;
        }
        for p in 0..k {
            if peeled.contains(&cluster[p]) {
                limb[p] = true;
            }
        }
    }
}

/// See [`limb_parts`].
pub(super) const LIMB_STEP: f64 = 0.15;

/// The coarse merge of [`Params::coarse_step`] among the parts that are no
/// limbs ([`limb_parts`]); limbs stay as they are, however small their
/// thickness step (a maned head is only 17–21 % thinner than a lion's body,
/// a centaur's human torso 20–28 % thinner than its horse's).
pub(super) fn merge_all_but_tips(
    topo: &Topology,
    field: &Field,
    labels: &[u32],
    step: f64,
) -> Vec<u32> {
    let graph = PartGraph::new(topo, field, labels);
    let k = graph.len();
    let limb = limb_parts(topo, labels, &graph);
    let inner: Vec<bool> = labels.iter().map(|&l| !limb[l as usize]).collect();
    let merged = salience::merge_similar_thickness(topo, field, &inner, labels, step);
    // Inner faces carry merged labels < k, tips their own label + k.
    let joined: Vec<u32> = (0..labels.len())
        .map(|f| {
            if inner[f] {
                merged[f]
            } else {
                k as u32 + labels[f]
            }
        })
        .collect();
    let mut identity: Vec<u32> = (0..2 * k as u32).collect();
    salience::relabel(&vec![true; labels.len()], &joined, &mut identity)
}

/// [`Params::core_and_limbs`]: in each connected piece of the part adjacency
/// graph, the bulkiest part (largest Σ area · MSP) is the core; the core grows by every
/// neighbour whose mean MSP is at least its own (a part thicker than the
/// core is no limb of it: a body cut in two); every connected group of the
/// parts left (a limb with all its pieces) becomes one part — except that
/// two parts that both border the core and each hold at least
/// [`SIDE_BY_SIDE_HELD`] of their own vertices' minimum slices alone
/// ([`PartSlices`]) are two limbs side by side (folded legs that touch), not
/// joined across their shared boundary, and that a part with over
/// [`LIMB_BULK`] of its core's bulk is no limb and joins nothing (a head
/// whose boundary took a piece of the chest keeps off the foreleg below it).
pub(super) fn core_and_limbs(
    mesh: &Mesh,
    topo: &Topology,
    field: &Field,
    labels: &[u32],
    slices: usize,
) -> Vec<u32> {
    let nf = labels.len();
    let graph = PartGraph::new(topo, field, labels);
    let k = graph.len();
    if k < 3 {
        return labels.to_vec();
    }
    let (area, msp, adj) = (&graph.area, &graph.msp, &graph.adj);
    let mut piece = vec![NONE; k];
    let mut is_core = vec![false; k];
    // Per piece (indexed by its first part), the core's Σ area · MSP.
    let mut core_bulk = vec![0.0; k];
    for s in 0..k {
        if piece[s] != NONE {
            continue;
        }
        // The piece of the part graph, and its bulkiest part.
        let mut members = vec![s];
        piece[s] = s as u32;
        let mut i = 0;
        while i < members.len() {
            for &b in &adj[members[i]] {
                if piece[b as usize] == NONE {
                    piece[b as usize] = s as u32;
                    members.push(b as usize);
                }
            }
            i += 1;
        }
        let core = graph.bulkiest(members.iter().copied()).unwrap_or(s);
        // Grow it by neighbours at least as thick (the bar only rises, so a
        // neighbour once refused stays refused).
        is_core[core] = true;
        let (mut ca, mut cm) = (area[core], msp[core]);
        let mut grown = vec![core];
        let mut j = 0;
        while j < grown.len() {
            for &b in &adj[grown[j]] {
                let b = b as usize;
                if !is_core[b] && salience::rmsp_of(msp[b], area[b]) >= salience::rmsp_of(cm, ca) {
                    is_core[b] = true;
                    ca += area[b];
                    cm += msp[b];
                    grown.push(b);
                }
            }
            j += 1;
        }
        core_bulk[s] = cm;
    }
    // A part outside the core with over LIMB_BULK of its core's bulk is no
    // limb of it (a head that took a piece of the body): it joins nothing.
    let too_bulky = |p: usize| !is_core[p] && msp[p] > LIMB_BULK * core_bulk[piece[p] as usize];
    // Two limbs side by side (folded legs that touch) are no pieces of one
    // limb: each borders the core and holds its own slices.
    let on_core: Vec<bool> = (0..k)
        .map(|p| !is_core[p] && adj[p].iter().any(|&q| is_core[q as usize]))
        .collect();
    let mut sampler = None;
    let mut alone: Vec<Option<bool>> = vec![None; k];
    let mut side_by_side = |a: usize, b: usize| {
        let mut holds = |p: usize| {
            *alone[p].get_or_insert_with(|| {
                let s = sampler
                    .get_or_insert_with(|| PartSlices::new(mesh, topo, field, labels, k, slices));
                s.held(p, |l| l == p as u32)
                    .is_some_and(|h| h >= SIDE_BY_SIDE_HELD)
            })
        };
        on_core[a] && on_core[b] && holds(a) && holds(b)
    };
    // The core parts of a piece join; so does each group of the others.
    let mut parent: Vec<u32> = (0..k as u32).collect();
    for a in 0..k {
        for &b in &adj[a] {
            if is_core[a] == is_core[b as usize]
                && !too_bulky(a)
                && !too_bulky(b as usize)
                && !side_by_side(a, b as usize)
            {
                let (ra, rb) = (
                    salience::find(&mut parent, a as u32),
                    salience::find(&mut parent, b),
                );
                if ra != rb {
                    parent[ra.max(rb) as usize] = ra.min(rb);
                }
            }
        }
    }
    salience::relabel(&vec![true; nf], labels, &mut parent)
}

/// A part is a limb when the minimum slices of its vertices close around it:
/// a patch of the body's surface (a band round a hip, a strip on a folded
/// thigh) has the slices of the body. Each part with a bulkier neighbour:
/// its vertices inside it (every incident face in it), up to
/// [`PATCH_SAMPLES`] evenly in face order, walk their minimum slices
/// ([`msp::min_slice_faces`]); a slice is held when nine tenths of its faces
/// are the part's or a neighbouring limb's ([`limb_parts`]) of about its
/// thickness (within [`LIMB_STEP`]: the front and back of one torso); a part
/// holding under [`PATCH_HELD`] of its samples' slices joins its bulkiest
/// neighbour.
pub(super) fn merge_patches(
    mesh: &Mesh,
    topo: &Topology,
    field: &Field,
    labels: &[u32],
    slices: usize,
) -> Vec<u32> {
    let nf = labels.len();
    let graph = PartGraph::new(topo, field, labels);
    let np = graph.len();
    if np < 2 {
        return labels.to_vec();
    }
    let (msp, adj) = (&graph.msp, &graph.adj);
    let limb = limb_parts(topo, labels, &graph);
    let sampler = PartSlices::new(mesh, topo, field, labels, np, slices);
    let mut parent: Vec<u32> = (0..np as u32).collect();
    for part in 0..np {
        // The bulkiest neighbour, if bulkier than this part.
        let Some(big) = graph.bulkiest(adj[part].iter().map(|&q| q as usize)) else {
            continue;
        };
        if msp[big] <= msp[part] {
            continue;
        }
        // Limb neighbours as thick as this part: pieces of one limb.
        let rm = |q: usize| graph.rmsp(q);
        let mut twin = vec![false; np];
        for &q in &adj[part] {
            let q = q as usize;
            twin[q] = limb[q] && (rm(q) - rm(part)).abs() < LIMB_STEP * rm(q).max(rm(part));
        }
        let held = sampler.held(part, |l| l == part as u32 || twin[l as usize]);
        if held.is_some_and(|h| h < PATCH_HELD) {
            parent[part] = big as u32;
        }
    }
    salience::relabel(&vec![true; nf], labels, &mut parent)
}

/// The minimum slices of a part's own vertices (every incident face in the
/// part), up to [`PATCH_SAMPLES`] of them evenly in face order: which parts
/// they run through ([`msp::min_slice_faces`]).
pub(super) struct PartSlices<'a> {
    mesh: &'a Mesh,
    topo: &'a Topology,
    surf: &'a msp::SliceSurface,
    labels: &'a [u32],
    /// Per part, its own vertices in face order.
    inner: Vec<Vec<u32>>,
    slices: usize,
    gate: f64,
}

impl<'a> PartSlices<'a> {
    pub(super) fn new(
        mesh: &'a Mesh,
        topo: &'a Topology,
        field: &'a Field,
        labels: &'a [u32],
        k: usize,
        slices: usize,
    ) -> Self {
        let nv = mesh.n_vertices();
        let mut owner = vec![NONE; nv];
        let mut mixed = vec![false; nv];
        for (f, t) in mesh.triangles.iter().enumerate() {
            for &v in t {
                let v = v as usize;
                if owner[v] == NONE {
                    owner[v] = labels[f];
                } else if owner[v] != labels[f] {
                    mixed[v] = true;
                }
            }
        }
        let mut inner: Vec<Vec<u32>> = vec![Vec::new(); k];
        let mut seen = vec![false; nv];
        for t in &mesh.triangles {
            for &v in t {
                if !seen[v as usize] && !mixed[v as usize] {
                    seen[v as usize] = true;
                    inner[owner[v as usize] as usize].push(v);
                }
            }
        }
        let surf = field
            .slice_surface
            .get_or_init(|| msp::SliceSurface::identity(mesh, topo));
        PartSlices {
            mesh,
            topo,
            surf,
            labels,
            inner,
            slices,
            gate: 16.0 * field.mean_edge,
        }
    }

    /// The fraction of `part`'s sampled slices that are held by the parts
    /// `keep` accepts (nine tenths of their faces); `None` when the part has
    /// no vertex of its own.
    fn held(&self, part: usize, keep: impl Fn(u32) -> bool) -> Option<f64> {
        let verts = &self.inner[part];
        let n = verts.len().min(PATCH_SAMPLES);
        if n == 0 {
            return None;
        }
        let held = (0..n)
            .filter(|&i| {
                let v = verts[i * verts.len() / n] as usize;
                msp::min_slice_faces(self.mesh, self.topo, self.surf, v, self.slices, self.gate)
                    .is_some_and(|(_, _, faces)| {
                        let own = faces
                            .iter()
                            .filter(|&&f| keep(self.labels[f as usize]))
                            .count();
                        10 * own >= 9 * faces.len()
                    })
            })
            .count();
        Some(held as f64 / n as f64)
    }
}

/// See [`core_and_limbs`]. Measured on the pose sets (README): the folded
/// hind legs of the Sumner cat-07 hold 89 % and 95 % of their slices alone;
/// every pair of core-bordering parts that are one limb (a torso cut in
/// front and back, a lion's mane and shoulder) has a part holding 44 % or
/// less.
pub(super) const SIDE_BY_SIDE_HELD: f64 = 0.75;

/// See [`core_and_limbs`]. Measured on the pose sets (README): the parts
/// outside the core that other parts join hold at most 25 % of their core's
/// bulk (a centaur's human torso with its arms); the curled Sumner cat-07's
/// head, which took a piece of the chest and with it the foreleg, 58 %.
pub(super) const LIMB_BULK: f64 = 0.5;

/// See [`merge_patches`].
pub(super) const PATCH_SAMPLES: usize = 64;
/// See [`merge_patches`].
pub(super) const PATCH_HELD: f64 = 0.25;
