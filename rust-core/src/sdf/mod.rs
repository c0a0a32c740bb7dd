//! The Shape Diameter Function (Shapira, Shamir, Cohen-Or 2008), per vertex,
//! for side-by-side comparison with MSP.
//!
//! From each vertex a cone of rays (default 30 rays, 120° opening) is cast
//! against the inward normal; a ray counts when it first hits the inside of
//! the surface (the hit face's normal points along the ray). The SDF is the
//! average of the ray lengths within one standard deviation of their median,
//! weighted by the inverse angle to the cone axis. No smoothing or
//! normalisation is applied (values are diameters, in mesh units).

pub mod bvh;

use crate::mesh::{geometry, Mesh, Topology};
use crate::msp::{batched, frame, MspError, Progress};

/// Parameters of [`compute`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Params {
    /// Rays per vertex (default 30, as in the paper and CGAL).
    pub rays: usize,
    /// Full cone opening angle in degrees (default 120).
    pub cone_deg: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            rays: 30,
            cone_deg: 120.0,
        }
    }
}

/// SDF per vertex; `NaN` where no ray found the opposite wall.
pub fn compute(
    mesh: &Mesh,
    topo: &Topology,
    params: &Params,
    progress: Option<Progress>,
) -> Result<Vec<f64>, MspError> {
    let bad = |m: String| {
        Err(MspError::InvalidParams(format!(
            "invalid SDF parameters: {m}"
        )))
    };
    if !(1..=1024).contains(&params.rays) {
        return bad(format!("rays must be in 1..=1024, got {}", params.rays));
    }
    if !(params.cone_deg > 0.0 && params.cone_deg < 180.0) {
        return bad(format!(
            "cone_deg must be in (0, 180) degrees, got {}",
            params.cone_deg
        ));
    }
    topo.require_manifold()?;
    // Rays go against the vertex normals: flipped faces are turned first.
    let fixed = crate::mesh::orient::if_inconsistent(mesh, topo);
    let (mesh, topo) = fixed.as_ref().map_or((mesh, topo), |(m, t)| (m, t));
    let tree = bvh::Bvh::new(mesh);
    let normals = geometry::vertex_normals_area(mesh, topo);
    let face_n = geometry::face_normals(mesh);
    let eps = 1e-9 * geometry::bbox_diagonal(mesh);
    let half = params.cone_deg.to_radians() / 2.0;
    // Directions on the spherical cap (Vogel spiral), as (cos θ, sin θ, φ).
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let dirs: Vec<(f64, f64, f64, f64)> = (0..params.rays)
        .map(|i| {
            let c = 1.0 - (1.0 - half.cos()) * (i as f64 + 0.5) / params.rays as f64;
            let theta = c.clamp(-1.0, 1.0).acos();
            (c, theta.sin(), i as f64 * golden, theta)
        })
        .collect();
    let min_angle = dirs
        .iter()
        .map(|d| d.3)
        .fold(f64::INFINITY, f64::min)
        .max(1e-6);
    batched(mesh.n_vertices(), progress, 0.0, 1.0, |v| {
        let Some((n, t1, t2)) = frame::tangent_frame(mesh, topo, normals[v], v) else {
            return f64::NAN;
        };
        let o = mesh.positions[v];
        let own = topo.vertex_faces(v);
        let mut hits: Vec<(f64, f64)> = Vec::with_capacity(dirs.len());
        for &(c, s, phi, theta) in &dirs {
            let d = -n * c + (t1 * phi.cos() + t2 * phi.sin()) * s;
            let hit = tree.nearest(o, d, eps, f64::INFINITY, |f, _| !own.contains(&f));
            if let Some(h) = hit {
                if face_n[h.face as usize].dot(d) > 0.0 {
                    hits.push((h.t, 1.0 / theta.max(min_angle)));
                }
            }
        }
        if hits.is_empty() {
            return f64::NAN;
        }
        let mut lens: Vec<f64> = hits.iter().map(|h| h.0).collect();
        lens.sort_by(f64::total_cmp);
        let median = lens[lens.len() / 2];
        let mean = lens.iter().sum::<f64>() / lens.len() as f64;
        let sd = (lens.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lens.len() as f64).sqrt();
        let (mut sw, mut sl) = (0.0, 0.0);
        for &(l, w) in &hits {
            if (l - median).abs() <= sd {
                sw += w;
                sl += w * l;
            }
        }
        if sw > 0.0 {
            sl / sw
        } else {
            median
        }
    })
}
