//! `slicekit info` and `slicekit convert`.

use crate::input::{load, print_json};
use crate::CliResult;
use clap::Args;
use serde_json::json;
use slicekit_core::io::{self, Loaded};
use slicekit_core::mesh::{geometry, Topology};
use std::path::PathBuf;

#[derive(Args)]
pub struct InfoArgs {
    /// Mesh file (.obj, .ply, .off, .stl; optionally .gz).
    pub mesh: PathBuf,
    /// Fail (exit 1) unless the mesh is a closed manifold, as the algorithms require.
    #[arg(long)]
    pub strict: bool,
    /// Print JSON (the default for info; accepted for uniformity).
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct ConvertArgs {
    /// Input mesh.
    pub mesh: PathBuf,
    /// Output mesh; the format follows the extension. PLY keeps properties.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Fail unless the input is a closed manifold.
    #[arg(long)]
    pub strict: bool,
    /// Weld open seams: boundary edges whose ends lie within DISTANCE of
    /// each other (mesh units; without a value, at exactly the same place)
    /// are zipped, so a file that repeats vertices per face or along seams
    /// becomes one connected surface; vertices that only coincide stay apart.
    /// Faces that lose a corner or repeat another are dropped. Runs before
    /// the other repairs.
    #[arg(long, value_name = "DISTANCE", num_args = 0..=1, default_missing_value = "0")]
    pub weld: Option<f64>,
    /// Turn faces flipped against their neighbours, each closed component
    /// facing outward (as Blender's Recalculate Outside).
    #[arg(long)]
    pub orient: bool,
    /// Split non-manifold edges and vertices: where sheets touch, each gets
    /// its own copy of the vertices there (appended after the input's, so
    /// vertex ids are kept; PLY vertex properties are copied along).
    #[arg(long)]
    pub split_non_manifold: bool,
    #[command(flatten)]
    pub fill: FillArgs,
}

/// How `--fill-holes` patches a hole.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum HolePatch {
    /// Triangulated to continue the surface, refined to the edge length
    /// around the hole, faired (after Liepa 2003).
    Refined,
    /// A fan around the loop's centroid (one face for a triangle).
    Fan,
}

/// The hole-filling options of `convert` and `skeleton`.
#[derive(Args, Clone, Debug)]
pub struct FillArgs {
    /// Close boundary loops of at most N edges (new vertices and faces are
    /// appended after the input's).
    #[arg(long, value_name = "N")]
    pub fill_holes: Option<usize>,
    /// The patch of --fill-holes.
    #[arg(long, value_enum, default_value = "refined", value_name = "PATCH")]
    pub hole_patch: HolePatch,
    /// --fill-holes leaves every hole open when the patches would be more
    /// than this fraction of the surface (a grid or a half shell is not a
    /// mesh with holes); 1 = no limit.
    #[arg(long, value_name = "F", default_value_t = 0.25)]
    pub max_patch_area: f64,
}

impl FillArgs {
    /// The core's parameters, when --fill-holes is given.
    pub fn params(&self) -> Result<Option<slicekit_core::mesh::FillParams>, String> {
        fill_params(self.fill_holes, self.hole_patch, self.max_patch_area)
    }
}

/// The core's parameters of `--fill-holes N --hole-patch P --max-patch-area F`
/// (`None` without N). A fraction ≥ 1 is no limit as it stands: the patches
/// are never more than the whole surface.
pub fn fill_params(
    fill_holes: Option<usize>,
    patch: HolePatch,
    max_patch_area: f64,
) -> Result<Option<slicekit_core::mesh::FillParams>, String> {
    if !(max_patch_area >= 0.0 && max_patch_area.is_finite()) {
        return Err(format!(
            "--max-patch-area must be a fraction >= 0 (1 = no limit), got {max_patch_area}"
        ));
    }
    Ok(fill_holes.map(|max_edges| slicekit_core::mesh::FillParams {
        max_edges,
        patch: match patch {
            HolePatch::Refined => slicekit_core::mesh::Patch::Refined,
            HolePatch::Fan => slicekit_core::mesh::Patch::Fan,
        },
        max_area_fraction: max_patch_area,
    }))
}

/// The line `convert` and `skeleton` print after filling.
pub fn filled_line(
    r: &slicekit_core::mesh::Filled,
    params: &slicekit_core::mesh::FillParams,
) -> String {
    if r.ambiguous {
        "not filled: the boundary is not a set of separate loops (non-manifold edges or vertices on it; --split-non-manifold first)".into()
    } else if r.too_large {
        format!(
            "not filled: the patches would be {:.0} % of the surface (over --max-patch-area {}); {} boundary loop(s) left open",
            100.0 * r.patch_area_fraction,
            params.max_area_fraction,
            r.left
        )
    } else {
        format!(
            "filled: {} hole(s) of at most {} edges with {} face(s) and {} new vertices ({:.1} % of the area); {} boundary loop(s) left open",
            r.holes,
            params.max_edges,
            r.faces_added,
            r.vertices_added,
            100.0 * r.patch_area_fraction,
            r.left
        )
    }
}

/// The `info` JSON of a loaded mesh.
pub fn info_json(l: &Loaded, topo: &Topology) -> serde_json::Value {
    let comps = topo.components(&l.mesh);
    json!({
        "format": l.format.name(),
        "vertices": l.mesh.n_vertices(),
        "faces": l.mesh.n_faces(),
        "components": topo.n_components,
        "boundary_edges": topo.boundary_edges.len(),
        // Edges per hole, longest first (null when ambiguous: non-manifold).
        "boundary_loops": slicekit_core::mesh::holes::boundary_loops(&l.mesh, topo).map(|v| {
            let mut n: Vec<usize> = v.iter().map(Vec::len).collect();
            n.sort_unstable_by(|a, b| b.cmp(a));
            n
        }),
        // Boundary vertices `convert --weld` would merge (open seams).
        "open_seam_vertices": if topo.boundary_edges.is_empty() {
            0
        } else {
            slicekit_core::mesh::weld(&l.mesh, topo, 0.0).map_or(0, |(_, r)| r.merged)
        },
        "non_manifold_edges": topo.non_manifold_edges.len(),
        "non_manifold_vertices": topo.non_manifold_vertices.len(),
        "inconsistently_oriented_edges": topo.inconsistent_edges.len(),
        "edges": topo.edges.len(),
        "euler_characteristic": comps.iter().map(|c| c.euler_characteristic).sum::<i64>(),
        "genus": topo.genus(&l.mesh),
        "bbox_diagonal": geometry::bbox_diagonal(&l.mesh),
        "repairs": l.report,
        "vertex_properties": l.attributes.vertex.iter().map(|p| p.name.clone()).collect::<Vec<_>>(),
        "face_properties": l.attributes.face.iter().map(|p| p.name.clone()).collect::<Vec<_>>(),
    })
}

pub fn run(a: InfoArgs) -> CliResult {
    let l = load(&a.mesh)?;
    let topo = Topology::new(&l.mesh);
    if a.strict {
        topo.require_closed_manifold()
            .map_err(|e| format!("{}: {e}", a.mesh.display()))?;
    }
    print_json(&info_json(&l, &topo))
}

pub fn convert(a: ConvertArgs) -> CliResult {
    io::Format::from_path(&a.output)?;
    let mut l = load(&a.mesh)?;
    let at = |e: slicekit_core::MeshError| format!("{}: {e}", a.mesh.display());
    // Connectivity only when a check or a repair needs it. The repairs run
    // first (welding, splitting, filling, then orientation, which needs a
    // manifold mesh) and `--strict` checks what is written.
    if let Some(tol) = a.weld {
        let (m, r) = slicekit_core::mesh::weld(&l.mesh, &Topology::new(&l.mesh), tol)
            .ok_or_else(|| format!("--weld {tol}: the distance must be finite and ≥ 0"))?;
        for p in &mut l.attributes.vertex {
            p.values = r
                .kept_vertices
                .iter()
                .map(|&v| p.values[v as usize])
                .collect();
        }
        for p in &mut l.attributes.face {
            p.values = r.kept_faces.iter().map(|&f| p.values[f as usize]).collect();
        }
        l.mesh = m;
        eprintln!(
            "welded: {} vertices merged; {} collapsed and {} repeated face(s) dropped",
            r.merged, r.collapsed_faces, r.repeated_faces
        );
    }
    if a.strict || a.orient || a.split_non_manifold || a.fill.fill_holes.is_some() {
        let mut topo = Topology::new(&l.mesh);
        if a.split_non_manifold {
            let (m, r) = slicekit_core::mesh::split_non_manifold(&l.mesh, &topo);
            for p in &mut l.attributes.vertex {
                let copies: Vec<f64> = r
                    .copied_from
                    .iter()
                    .map(|&v| p.values[v as usize])
                    .collect();
                p.values.extend(copies);
            }
            l.mesh = m;
            topo = Topology::new(&l.mesh);
            eprintln!(
                "split: {} non-manifold edge(s), {} vertex copies appended",
                r.edges,
                r.copied_from.len()
            );
            topo.require_manifold().map_err(at)?;
        }
        if let Some(fp) = a.fill.params()? {
            let (m, r) = slicekit_core::mesh::fill_holes_with(&l.mesh, &topo, &fp);
            for p in &mut l.attributes.vertex {
                p.values.resize(m.n_vertices(), 0.0);
            }
            for p in &mut l.attributes.face {
                p.values.resize(m.n_faces(), 0.0);
            }
            l.mesh = m;
            topo = Topology::new(&l.mesh);
            eprintln!("{}", filled_line(&r, &fp));
        }
        if a.orient {
            let sense = slicekit_core::mesh::Sense::Outward;
            let (m, r) = slicekit_core::mesh::orient(&l.mesh, &topo, sense).map_err(at)?;
            // Turning faces changes no edge, boundary or manifoldness:
            // `topo` still answers `--strict`.
            l.mesh = m;
            eprintln!(
                "oriented: {} face(s) turned, {} closed component(s) turned inside out",
                r.flipped_faces, r.inverted_components
            );
        }
        if a.strict {
            topo.require_closed_manifold().map_err(at)?;
        }
    }
    io::write_mesh(&a.output, &l.mesh, &l.attributes)?;
    Ok(())
}
