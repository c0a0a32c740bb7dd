//! The limbs of [`Params::parts`](super::Params::parts): which level-1
//! part of the segmentation (issue 4's body + limbs) each vertex lies in, the
//! body marked [`CORE`]. Branch removal then keeps one branch per limb
//! ([`Cut::Parts`](super::branches::Cut::Parts)).

use super::branches::CORE;
use super::SkeletonError;
use crate::mesh::{Mesh, Topology};

/// [`Params::parts`](super::Params::parts): per vertex, its limb in the segmentation's level 1
/// (default settings, the given MSP), or [`CORE`] in the body —
/// the bulkiest level-1 part (Σ area · MSP) of its connected component, as
/// the segmentation's own core-and-limbs step picks it. Stops (cancelled)
/// when `stop` is set.
pub fn limb_parts(
    mesh: &Mesh,
    topo: &Topology,
    msp: &[f64],
    stop: &std::sync::atomic::AtomicBool,
) -> Result<Vec<u32>, SkeletonError> {
    use crate::segment;
    let watch = |_: f32| !stop.load(std::sync::atomic::Ordering::Relaxed);
    let seg = segment::segment_with_progress(
        mesh,
        topo,
        Some(msp),
        &segment::Params::default(),
        Some(&watch),
    )
    .map_err(|e| match e {
        segment::SegError::Cancelled => SkeletonError::Cancelled,
        e => SkeletonError::Internal(format!("segmentation for the limbs: {e}")),
    })?;
    let Some(level) = seg.levels.first() else {
        return Ok(vec![CORE; mesh.n_vertices()]);
    };
    let area = crate::mesh::geometry::face_areas(mesh);
    let mut bulk: rustc_hash::FxHashMap<(u32, u32), f64> = Default::default();
    for (f, t) in mesh.triangles.iter().enumerate() {
        let m = t.iter().map(|&v| msp[v as usize]).sum::<f64>() / 3.0;
        *bulk.entry((topo.face_component[f], level[f])).or_default() += area[f] * m;
    }
    let mut core: rustc_hash::FxHashMap<u32, (f64, u32)> = Default::default();
    for (&(c, l), &b) in &bulk {
        let e = core.entry(c).or_insert((b, l));
        // Ties to the lower label, so the map's order does not matter.
        if b > e.0 || (b == e.0 && l < e.1) {
            *e = (b, l);
        }
    }
    let mut part = vec![CORE; mesh.n_vertices()];
    for (f, t) in mesh.triangles.iter().enumerate() {
        let l = level[f];
        if core[&topo.face_component[f]].1 != l {
            for &v in t {
                part[v as usize] = l;
            }
        }
    }
    Ok(part)
}
