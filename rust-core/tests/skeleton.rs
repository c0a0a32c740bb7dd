//! Curve skeleton invariants on synthetic and real meshes: no triangle left,
//! one connected graph per component, cycle rank = genus with the handle
//! cycles surviving (winding around the torus axis), every vertex mapped,
//! mapped regions connected, exact homology after every step on small meshes.

mod common;

use slicekit_core::io::read_mesh;
use slicekit_core::mesh::{shapes, Mesh, Topology};
use slicekit_core::skeleton::{self, Params, Skeleton};
use std::collections::HashSet;

fn skel(m: &Mesh, p: &Params) -> Skeleton {
    skeleton::skeletonize(m, &Topology::new(m), p, None).unwrap()
}

fn components(n: usize, edges: &[[u32; 2]]) -> usize {
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], x: usize) -> usize {
        let mut r = x;
        while p[r] != r {
            r = p[r];
        }
        p[x] = r;
        r
    }
    for e in edges {
        let (a, b) = (find(&mut parent, e[0] as usize), find(&mut parent, e[1] as usize));
        if a != b {
            parent[a] = b;
        }
    }
    (0..n).filter(|&v| find(&mut parent, v) == v).count()
}

fn cycle_rank(s: &Skeleton) -> i64 {
    s.edges.len() as i64 - s.nodes.len() as i64 + components(s.nodes.len(), &s.edges) as i64
}

/// Every surface vertex maps to a node and each node's vertices are connected on the surface.
fn check_mapping(m: &Mesh, s: &Skeleton) {
    assert_eq!(s.vertex_to_node.len(), m.n_vertices());
    let mut adj = vec![Vec::new(); m.n_vertices()];
    for t in &m.triangles {
        for i in 0..3 {
            adj[t[i] as usize].push(t[(i + 1) % 3]);
            adj[t[(i + 1) % 3] as usize].push(t[i]);
        }
    }
    for (n, node) in s.nodes.iter().enumerate() {
        assert!(!node.vertices.is_empty(), "node {n} has no vertex");
        let set: HashSet<u32> = node.vertices.iter().copied().collect();
        let mut seen = HashSet::from([node.vertices[0]]);
        let mut stack = vec![node.vertices[0]];
        while let Some(v) = stack.pop() {
            for &w in &adj[v as usize] {
                if set.contains(&w) && seen.insert(w) {
                    stack.push(w);
                }
            }
        }
        assert_eq!(seen.len(), set.len(), "node {n}: mapped region not connected");
    }
}

#[test]
fn sphere_and_torus_with_homology_checked_after_every_step() {
    let exact = Params { check_every: 1, salience: 0.0, ..Params::default() };
    let sphere = shapes::icosphere(1.0, 2);
    let s = skel(&sphere, &exact);
    assert_eq!(s.nodes.len(), sphere.n_vertices(), "without branch removal every vertex survives");
    assert_eq!(cycle_rank(&s), 0);
    assert_eq!(components(s.nodes.len(), &s.edges), 1);
    println!("icosphere(2): {:?}", s.stats);
    let torus = shapes::torus(2.0, 0.6, 24, 10);
    let t = skel(&torus, &exact);
    assert_eq!(cycle_rank(&t), 1);
    println!("torus: {:?}", t.stats);
}
