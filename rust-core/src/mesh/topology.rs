use super::{Mesh, MeshError};

/// Marks a missing neighbour (boundary or non-manifold edge).
pub const NONE: u32 = u32::MAX;

/// Connectivity of a [`Mesh`], built once in O(F log F) and shared by reference
/// by every algorithm (geometry-central's "require once" idea).
#[derive(Clone, Debug)]
pub struct Topology {
    /// CSR: the faces around vertex `v` are `vf[vf_start[v]..vf_start[v+1]]`.
    pub vf_start: Vec<u32>,
    pub vf: Vec<u32>,
    /// Undirected edges, `e[0] < e[1]`, sorted.
    pub edges: Vec<[u32; 2]>,
    /// CSR: faces incident to edge `e` are `ef[ef_start[e]..ef_start[e+1]]`.
    pub ef_start: Vec<u32>,
    pub ef: Vec<u32>,
    /// Edge id of face `f`'s side `i`, which runs from corner `i` to corner `i+1`.
    pub face_edges: Vec<[u32; 3]>,
    /// Face across side `i` of face `f`, or [`NONE`] on a boundary or
    /// non-manifold edge.
    pub face_neighbors: Vec<[u32; 3]>,
    /// Edges with one incident face.
    pub boundary_edges: Vec<u32>,
    /// Edges with three or more incident faces.
    pub non_manifold_edges: Vec<u32>,
    /// Vertices whose incident faces form more than one edge-connected fan.
    pub non_manifold_vertices: Vec<u32>,
    /// Edges whose two faces traverse them in the same direction.
    pub inconsistent_edges: Vec<u32>,
    /// Connected component of each face (edge-connected), `0..n_components`.
    pub face_component: Vec<u32>,
    pub n_components: usize,
}

/// Per-component summary.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ComponentInfo {
    pub faces: usize,
    pub vertices: usize,
    pub edges: usize,
    pub euler_characteristic: i64,
    /// `(2 − χ)/2` for a closed manifold component, else `None`.
    pub genus: Option<i64>,
}

impl Topology {
    /// Builds all connectivity of `mesh`.
    pub fn new(mesh: &Mesh) -> Topology {
        let nv = mesh.n_vertices();
        let nf = mesh.n_faces();
        // vertex -> faces
        let mut vf_start = vec![0u32; nv + 1];
        for t in &mesh.triangles {
            for &v in t {
                vf_start[v as usize + 1] += 1;
            }
        }
        for i in 0..nv {
            vf_start[i + 1] += vf_start[i];
        }
        let mut fill = vf_start.clone();
        let mut vf = vec![0u32; 3 * nf];
        for (f, t) in mesh.triangles.iter().enumerate() {
            for &v in t {
                vf[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        // half-edges sorted by undirected key
        let mut half: Vec<(u64, u32)> = Vec::with_capacity(3 * nf);
        for (f, t) in mesh.triangles.iter().enumerate() {
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                let key = ((a.min(b) as u64) << 32) | a.max(b) as u64;
                half.push((key, (f as u32) << 2 | i as u32));
            }
        }
        half.sort_unstable();
        let mut edges = Vec::with_capacity(3 * nf / 2 + 1);
        let mut ef_start = Vec::with_capacity(3 * nf / 2 + 2);
        let mut ef = Vec::with_capacity(3 * nf);
        let mut face_edges = vec![[NONE; 3]; nf];
        let mut face_neighbors = vec![[NONE; 3]; nf];
        let mut boundary_edges = Vec::new();
        let mut non_manifold_edges = Vec::new();
        let mut inconsistent_edges = Vec::new();
        let mut i = 0;
        while i < half.len() {
            let key = half[i].0;
            let mut j = i;
            while j < half.len() && half[j].0 == key {
                j += 1;
            }
            let e = edges.len() as u32;
            edges.push([(key >> 32) as u32, key as u32]);
            ef_start.push(ef.len() as u32);
            for h in &half[i..j] {
                let (f, s) = (h.1 >> 2, h.1 & 3);
                face_edges[f as usize][s as usize] = e;
                ef.push(f);
            }
            match j - i {
                1 => boundary_edges.push(e),
                2 => {
                    let (f0, s0) = ((half[i].1 >> 2) as usize, (half[i].1 & 3) as usize);
                    let (f1, s1) = ((half[i + 1].1 >> 2) as usize, (half[i + 1].1 & 3) as usize);
                    face_neighbors[f0][s0] = f1 as u32;
                    face_neighbors[f1][s1] = f0 as u32;
                    let a0 = mesh.triangles[f0][s0];
                    let a1 = mesh.triangles[f1][s1];
                    if a0 == a1 {
                        inconsistent_edges.push(e);
                    }
                }
                _ => non_manifold_edges.push(e),
            }
            i = j;
        }
        ef_start.push(ef.len() as u32);

        let mut topo = Topology {
            vf_start,
            vf,
            edges,
            ef_start,
            ef,
            face_edges,
            face_neighbors,
            boundary_edges,
            non_manifold_edges,
            non_manifold_vertices: Vec::new(),
            inconsistent_edges,
            face_component: Vec::new(),
            n_components: 0,
        };
        topo.non_manifold_vertices = topo.find_non_manifold_vertices(mesh);
        let (fc, nc) = topo.find_components();
        topo.face_component = fc;
        topo.n_components = nc;
        topo
    }

    /// Faces around vertex `v`.
    #[inline]
    pub fn vertex_faces(&self, v: usize) -> &[u32] {
        &self.vf[self.vf_start[v] as usize..self.vf_start[v + 1] as usize]
    }

    /// Faces around edge `e`.
    #[inline]
    pub fn edge_faces(&self, e: usize) -> &[u32] {
        &self.ef[self.ef_start[e] as usize..self.ef_start[e + 1] as usize]
    }

    /// True when no edge is boundary or non-manifold and no vertex is non-manifold.
    pub fn is_closed_manifold(&self) -> bool {
        self.boundary_edges.is_empty() && self.is_manifold()
    }

    /// True when no edge has more than two faces and every vertex is one fan.
    pub fn is_manifold(&self) -> bool {
        self.non_manifold_edges.is_empty() && self.non_manifold_vertices.is_empty()
    }

    /// Error unless the mesh is manifold (boundaries allowed), naming the
    /// offending edges (as vertex pairs) and vertices.
    pub fn require_manifold(&self) -> Result<(), MeshError> {
        if self.is_manifold() {
            return Ok(());
        }
        Err(MeshError::NonManifold {
            edges: self
                .non_manifold_edges
                .iter()
                .map(|&e| self.edges[e as usize])
                .collect(),
            vertices: self.non_manifold_vertices.clone(),
        })
    }

    /// Error unless the mesh is a closed manifold.
    pub fn require_closed_manifold(&self) -> Result<(), MeshError> {
        self.require_manifold()?;
        if self.boundary_edges.is_empty() {
            return Ok(());
        }
        Err(MeshError::Open {
            count: self.boundary_edges.len(),
            examples: self
                .boundary_edges
                .iter()
                .take(10)
                .map(|&e| self.edges[e as usize])
                .collect(),
        })
    }

    fn find_non_manifold_vertices(&self, mesh: &Mesh) -> Vec<u32> {
        let mut out = Vec::new();
        let mut stack = Vec::new();
        let mut seen: Vec<u32> = Vec::new();
        for v in 0..mesh.n_vertices() {
            let faces = self.vertex_faces(v);
            if faces.len() <= 1 {
                continue;
            }
            // Flood over faces around v through manifold edges that contain v.
            seen.clear();
            stack.clear();
            stack.push(faces[0]);
            seen.push(faces[0]);
            while let Some(f) = stack.pop() {
                let t = mesh.triangles[f as usize];
                for s in 0..3 {
                    if t[s] as usize != v && t[(s + 1) % 3] as usize != v {
                        continue;
                    }
                    let g = self.face_neighbors[f as usize][s];
                    if g != NONE && !seen.contains(&g) {
                        seen.push(g);
                        stack.push(g);
                    }
                }
            }
            if seen.len() != faces.len() {
                out.push(v as u32);
            }
        }
        out
    }

    fn find_components(&self) -> (Vec<u32>, usize) {
        let nf = self.face_edges.len();
        let mut comp = vec![NONE; nf];
        let mut n = 0u32;
        let mut stack = Vec::new();
        for start in 0..nf {
            if comp[start] != NONE {
                continue;
            }
            comp[start] = n;
            stack.push(start as u32);
            while let Some(f) = stack.pop() {
                for &e in &self.face_edges[f as usize] {
                    for &g in self.edge_faces(e as usize) {
                        if comp[g as usize] == NONE {
                            comp[g as usize] = n;
                            stack.push(g);
                        }
                    }
                }
            }
            n += 1;
        }
        (comp, n as usize)
    }

    /// Euler characteristic and genus per connected component.
    pub fn components(&self, mesh: &Mesh) -> Vec<ComponentInfo> {
        let nc = self.n_components;
        let mut faces = vec![0usize; nc];
        let mut verts = vec![0usize; nc];
        let mut edges = vec![0usize; nc];
        let mut open = vec![false; nc];
        for &c in &self.face_component {
            faces[c as usize] += 1;
        }
        for (e, _) in self.edges.iter().enumerate() {
            let c = self.face_component[self.edge_faces(e)[0] as usize] as usize;
            edges[c] += 1;
            if self.edge_faces(e).len() != 2 {
                open[c] = true;
            }
        }
        for v in 0..mesh.n_vertices() {
            if let Some(&f) = self.vertex_faces(v).first() {
                verts[self.face_component[f as usize] as usize] += 1;
            }
        }
        for &v in &self.non_manifold_vertices {
            let f = self.vertex_faces(v as usize)[0];
            open[self.face_component[f as usize] as usize] = true;
        }
        (0..nc)
            .map(|c| {
                let chi = verts[c] as i64 - edges[c] as i64 + faces[c] as i64;
                ComponentInfo {
                    faces: faces[c],
                    vertices: verts[c],
                    edges: edges[c],
                    euler_characteristic: chi,
                    genus: if open[c] { None } else { Some((2 - chi) / 2) },
                }
            })
            .collect()
    }

    /// Total genus when every component is a closed manifold, else `None`.
    pub fn genus(&self, mesh: &Mesh) -> Option<i64> {
        self.components(mesh).iter().map(|c| c.genus).sum()
    }
}
