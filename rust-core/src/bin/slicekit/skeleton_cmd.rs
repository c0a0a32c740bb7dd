//! `slicekit skeleton`: curve skeleton by edge-swap degeneration (thesis Ch. 5).

use crate::input::{load, print_json};
use crate::CliResult;
use clap::Args;
use serde_json::json;
use slicekit_core::io::{self, Property, ScalarType};
use slicekit_core::mesh::{Mesh, Topology};
use slicekit_core::skeleton::{self, Params, Skeleton};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args)]
pub struct SkeletonArgs {
    /// Mesh file (closed, manifold, orientable; flipped faces are turned).
    pub mesh: PathBuf,
    /// Branch-removal salience threshold (Eq. 5.6); 0 keeps every vertex as a node.
    #[arg(long, default_value_t = Params::default().salience)]
    pub salience: f64,
    /// Keep this many tips instead of using --salience: branches are removed
    /// least salient first until N are left (0 = off). Steadier across poses
    /// than a threshold when you know how many limbs the shape has.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub tips: usize,
    /// One branch per limb instead of --salience / --tips: the mesh is
    /// segmented (as `slicekit segment`, level 1: body + limbs) and each
    /// limb keeps its most salient branch — the same tip count in every
    /// pose of a shape whose segmentation finds the same limbs.
    #[arg(long, conflicts_with_all = ["tips", "salience"])]
    pub parts: bool,
    /// Chord deferral: a flip whose new edge is longer than this many times
    /// the sum of its ends' ball radii waits, and a free triangle is
    /// collapsed first; 0 = the thesis's order only.
    #[arg(long, default_value_t = Params::default().chord)]
    pub chord: f64,
    /// Junctions closer than this many ball radii along the skeleton become
    /// one junction (no bone of almost no length between them); 0 = never.
    #[arg(long, default_value_t = Params::default().merge_junctions)]
    pub merge_junctions: f64,
    /// Dense nodes: the fraction, in (0, 1], of the pruned nodes along each
    /// kept edge that go back onto it as nodes.
    #[arg(long, default_value_t = Params::default().node_fraction)]
    pub node_fraction: f64,
    /// Path smoothing after each swap (Eq. 5.4–5.5; off by default, see README).
    #[arg(long)]
    pub smoothing: bool,
    /// Retrace the tree chains along the shrunk surface and smooth them:
    /// clean curves instead of zigzagging chords (off by default, see README).
    #[arg(long)]
    pub retrace: bool,
    /// An open mesh: zip its open seams and close its boundary loops of at
    /// most N edges first (as `convert --weld --fill-holes N --hole-patch
    /// fan`); the output maps the input's vertices. With
    /// --split-non-manifold the split comes after the welding, before the
    /// filling.
    #[arg(long, value_name = "N")]
    pub fill_holes: Option<usize>,
    #[command(flatten)]
    pub split: crate::input::SplitArg,
    /// The patch of --fill-holes: a fan by default (the patch is only the
    /// skeleton's: one vertex per hole, the least change to the surface the
    /// skeleton shrinks), or refined.
    #[arg(long, value_enum, default_value = "fan", value_name = "PATCH")]
    pub hole_patch: crate::info::HolePatch,
    /// --fill-holes leaves every hole open when the patches would be more
    /// than this fraction of the surface; 1 = no limit.
    #[arg(long, value_name = "F", default_value_t = 0.25)]
    pub max_patch_area: f64,
    /// Output JSON: nodes (p, r, msp), edges, vertex_to_node, branches.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Also write the skeleton as OBJ: nodes as `v`, each edge an `l`, grouped by branch (`g branchNN`); opens in Blender and MeshLab.
    #[arg(long)]
    pub obj: Option<PathBuf>,
    /// Also write the input mesh with the skeleton-to-surface map: vertex
    /// properties `skeleton_node`, `skeleton_branch` (-1 at a junction) and a
    /// colour per branch, junction regions grey (.ply keeps the properties;
    /// other formats get the geometry only).
    #[arg(long, value_name = "MESH")]
    pub regions: Option<PathBuf>,
    /// Print a summary (nodes, edges, branches, steps, time) as JSON.
    #[arg(long)]
    pub json: bool,
    /// Carry the skeleton of another pose of this mesh instead of computing
    /// one: REF_MESH is that pose (the same vertices and faces), REF_JSON its
    /// skeleton (`slicekit skeleton REF_MESH -o REF_JSON`). Every pose then
    /// has the same nodes, edges, branches and vertex map — one rig for all;
    /// each node moves with the rotation of its surface region.
    #[arg(long, num_args = 2, value_names = ["REF_MESH", "REF_JSON"],
          conflicts_with_all = ["parts", "tips", "salience", "fill_holes", "smoothing", "retrace"])]
    pub transfer: Option<Vec<PathBuf>>,
}

/// The vertex properties of `--regions`: node, branch (also as MeshLab's
/// `quality`, so Select by Quality picks a branch's region there) and colour
/// per vertex.
fn region_properties(s: &Skeleton) -> Vec<Property> {
    let node_branch = s.node_branches();
    let branch: Vec<i32> = s
        .vertex_to_node
        .iter()
        .map(|&n| node_branch[n as usize])
        .collect();
    let branch_f: Vec<f64> = branch.iter().map(|&b| b as f64).collect();
    let mut props = vec![
        Property::new(
            "skeleton_node",
            ScalarType::I32,
            s.vertex_to_node.iter().map(|&n| n as f64).collect(),
        ),
        Property::new("skeleton_branch", ScalarType::I32, branch_f.clone()),
        crate::output::quality(branch_f),
    ];
    let mut rgb =
        crate::seg_cmd::label_colors(&branch.iter().map(|&b| b.max(0) as u32).collect::<Vec<_>>());
    for (v, _) in branch.iter().enumerate().filter(|(_, &b)| b < 0) {
        for c in &mut rgb {
            c.values[v] = 128.0;
        }
    }
    props.extend(rgb);
    props
}

/// The skeleton as OBJ: nodes as `v`, every edge its own two-vertex `l`
/// (MeshLab's reader takes only the first two vertices of a longer `l`, so a
/// polyline per branch showed there as one edge per branch), the edges of
/// each branch under a group `g branchNN` in the branch's order, edges on no
/// branch (none on a tree) under `g other`.
pub fn obj_text(s: &Skeleton) -> String {
    use std::fmt::Write;
    let mut out = String::from(
        "# SliceKit curve skeleton: nodes as v, edges as l, grouped by branch (g branchNN)\n",
    );
    for n in &s.nodes {
        let _ = writeln!(out, "v {} {} {}", n.p[0], n.p[1], n.p[2]);
    }
    let width = s.branches.len().max(1).to_string().len().max(2);
    let mut covered = std::collections::HashSet::new();
    for (k, b) in s.branches.iter().enumerate() {
        let _ = writeln!(out, "g branch{:0width$}", k + 1);
        for w in b.windows(2) {
            let _ = writeln!(out, "l {} {}", w[0] + 1, w[1] + 1);
            covered.insert((w[0].min(w[1]), w[0].max(w[1])));
        }
    }
    let rest: Vec<_> = s
        .edges
        .iter()
        .filter(|e| !covered.contains(&(e[0].min(e[1]), e[0].max(e[1]))))
        .collect();
    if !rest.is_empty() {
        out.push_str("g other\n");
        for e in rest {
            let _ = writeln!(out, "l {} {}", e[0] + 1, e[1] + 1);
        }
    }
    out
}

pub fn run(a: SkeletonArgs) -> CliResult {
    if a.output.is_none() && a.obj.is_none() && a.regions.is_none() && !a.json {
        return Err(
            "nothing to do: give -o OUT.json, --obj OUT.obj, --regions OUT.ply or --json".into(),
        );
    }
    // Text under a mesh format's name would not open as that format (the
    // OBJ text may be named .obj or .obj.gz).
    for (path, flag, kind, own) in [
        (&a.output, "-o", "JSON", "json"),
        (&a.obj, "--obj", "OBJ text", "obj"),
    ] {
        let Some(p) = path.as_deref() else { continue };
        if io::Format::from_path(p).is_ok() && !crate::output::text_ext(p, own) {
            let p = p.display();
            return Err(format!(
                "{flag} {p}: the skeleton is written there as {kind}; name it .{own}"
            )
            .into());
        }
    }
    crate::output::check(a.regions.as_deref(), None)?;
    if let Some(t) = &a.transfer {
        return run_transfer(&a, &t[0], &t[1]);
    }
    let mut l = load(&a.mesh)?;
    // The mesh as read, kept for --regions once a repair replaces it (the
    // skeleton may run on a welded, split or filled copy).
    let mut input: Option<Mesh> = None;
    let mut replace = |mesh: &mut Mesh, m: Mesh| {
        let read = std::mem::replace(mesh, m);
        if a.regions.is_some() && input.is_none() {
            input = Some(read);
        }
    };
    let t0 = Instant::now();
    let mut topo = Topology::new(&l.mesh);
    let n_input = l.mesh.n_vertices();
    // Input vertex → vertex of the mesh skeletonised (the identity unless seams were welded).
    let mut vertex_of: Vec<u32> = (0..n_input as u32).collect();
    let fill = crate::info::fill_params(a.fill_holes, a.hole_patch, a.max_patch_area)?;
    let open = !topo.boundary_edges.is_empty();
    if let Some((m, r)) = fill
        .filter(|_| open)
        .and_then(|_| slicekit_core::mesh::weld(&l.mesh, &topo, 0.0))
        .filter(|(_, r)| r.merged > 0)
    {
        eprintln!("welded: {} vertices on open seams", r.merged);
        vertex_of = r.welded_to;
        replace(&mut l.mesh, m);
        topo = Topology::new(&l.mesh);
    }
    // Copies are appended: `vertex_of` still points at the input's vertices.
    if let Some((m, t)) = a.split.apply(&l.mesh, &topo) {
        replace(&mut l.mesh, m);
        topo = t;
    }
    if let Some(fp) = fill.filter(|_| !topo.boundary_edges.is_empty()) {
        let (m, r) = slicekit_core::mesh::fill_holes_with(&l.mesh, &topo, &fp);
        eprintln!("{}", crate::info::filled_line(&r, &fp));
        replace(&mut l.mesh, m);
        topo = Topology::new(&l.mesh);
    }
    let params = Params {
        salience: a.salience,
        tips: a.tips,
        parts: a.parts,
        smoothing: a.smoothing,
        retrace: a.retrace,
        chord: a.chord,
        merge_junctions: a.merge_junctions,
        node_fraction: a.node_fraction,
        ..Params::default()
    };
    let s = crate::msp_cmd::with_bar("skeleton", |p| {
        skeleton::skeletonize(&l.mesh, &topo, &params, p)
    })
    .map_err(|e| format!("{}: {e}", a.mesh.display()))?;
    let mut s = s;
    // Back on the input's vertices (the patches' centres are not among them).
    s.vertex_to_node = vertex_of
        .iter()
        .map(|&v| s.vertex_to_node[v as usize])
        .collect();
    for n in &mut s.nodes {
        n.vertices.clear();
    }
    for (v, &k) in s.vertex_to_node.iter().enumerate() {
        s.nodes[k as usize].vertices.push(v as u32);
    }
    let secs = t0.elapsed().as_secs_f64();
    let summary = json!({
        "steps": s.stats,
        "steps_per_vertex": s.stats.steps as f64 / n_input.max(1) as f64,
        "phase_seconds": s.phases,
    });
    write_outputs(&a, &s, input.as_ref().unwrap_or(&l.mesh), secs, summary)
}

/// `--transfer REF_MESH REF_JSON`: the reference pose's skeleton carried to
/// this pose ([`skeleton::transfer`]).
fn run_transfer(a: &SkeletonArgs, ref_mesh: &Path, ref_json: &Path) -> CliResult {
    let target = load(&a.mesh)?.mesh;
    let reference = load(ref_mesh)?.mesh;
    let t0 = Instant::now();
    // io's reader: it names the path and gunzips (`skeleton -o k.json.gz`).
    let bytes = io::read_file_bytes(ref_json)?;
    let text = String::from_utf8(bytes).map_err(|e| format!("{}: {e}", ref_json.display()))?;
    let s = skeleton::transfer::from_json(&text, reference.n_vertices())
        .map_err(|e| format!("{}: {e}", ref_json.display()))?;
    let tp = skeleton::transfer::Params::default();
    let (s, report) = skeleton::transfer::transfer(&s, &reference, &target, &tp)
        .map_err(|e| format!("{} → {}: {e}", ref_mesh.display(), a.mesh.display()))?;
    let secs = t0.elapsed().as_secs_f64();
    let summary = json!({ "transfer": report });
    write_outputs(a, &s, &target, secs, summary)
}

/// Writes `-o`, `--obj`, `--regions` (over `mesh`, the input as read) and
/// the `--json` summary, `extra`'s fields appended.
fn write_outputs(
    a: &SkeletonArgs,
    s: &Skeleton,
    mesh: &Mesh,
    secs: f64,
    extra: serde_json::Value,
) -> CliResult {
    let n_input = mesh.n_vertices();
    if let Some(o) = &a.output {
        io::write_file(o, serde_json::to_string(s)?.as_bytes())?;
    }
    if let Some(o) = &a.obj {
        write_obj(o, s)?;
    }
    if let Some(o) = &a.regions {
        let attrs = io::Attributes {
            vertex: region_properties(s),
            ..Default::default()
        };
        io::write_mesh(o, mesh, &attrs)?;
    }
    if a.json {
        let nv = n_input.max(1);
        let mut out = json!({
            "nodes": s.nodes.len(),
            "tips": s.tip_count(),
            "kept_fraction": s.nodes.len() as f64 / nv as f64,
            "edges": s.edges.len(),
            "branches": s.branches.len(),
            "components": s.components(),
            "cycle_rank": s.cycle_rank(),
            "seconds": secs,
        });
        if let (Some(o), serde_json::Value::Object(e)) = (out.as_object_mut(), extra) {
            o.extend(e);
        }
        print_json(&out)?;
    }
    Ok(())
}

fn write_obj(path: &Path, s: &Skeleton) -> CliResult {
    io::write_file(path, obj_text(s).as_bytes())?;
    Ok(())
}
