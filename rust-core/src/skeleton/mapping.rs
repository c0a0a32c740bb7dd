//! The skeleton-to-surface map: regions of surface vertices grown from the
//! nodes, connected on the surface by construction.

use super::paths::OrdF;
use crate::mesh::Vec3;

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
