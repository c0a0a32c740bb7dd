//! The limbs of [`Params::parts`](super::Params::parts): which level-1
//! part of the segmentation (issue 4's body + limbs) each vertex lies in, the
//! body marked [`CORE`]. Branch removal then keeps one branch per limb
//! ([`Cut::Parts`](super::branches::Cut::Parts)).

use super::branches::CORE;
use super::SkeletonError;
use crate::mesh::{Mesh, Topology};

/// [`Params::parts`](super::Params::parts): per vertex, its limb in the
/// segmentation's level 1 (default settings, the given MSP), or [`CORE`] in
/// the body — the bulkiest level-1 part (Σ area · smoothed MSP, from the part
/// tree) of its connected component, the measure the segmentation's own
/// core-and-limbs step picks its core by. Stops (cancelled) when `stop` is set.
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
    // The part tree's level-1 nodes hold each part's area and RMSP (on the
    // segmentation's smoothed MSP): area · RMSP is the bulk its core step
    // compares. Per connected component (that of any face of the part), the
    // bulkiest, ties to the lower label.
    let mut component = vec![u32::MAX; seg.parts(0)];
    for (f, &l) in level.iter().enumerate() {
        component[l as usize] = topo.face_component[f];
    }
    let mut core: rustc_hash::FxHashMap<u32, (f64, u32)> = Default::default();
    for n in seg.tree.iter().filter(|n| n.level == 1) {
        let b = n.area * n.rmsp;
        let e = core
            .entry(component[n.label as usize])
            .or_insert((b, n.label));
        if b > e.0 {
            *e = (b, n.label);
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
