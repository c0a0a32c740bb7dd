//! `slicekit demo`: every capability that has landed, on the bundled triceratops.

use crate::info::info_json;
use crate::input::print_json;
use crate::msp_cmd::{field_attributes, stats, write_field};
use crate::render::{render_png, render_png_with, Overlay};
use crate::seg_cmd::label_colors;
use crate::CliResult;
use clap::Args;
use serde_json::json;
use slicekit_core::io::{self, Format};
use slicekit_core::io::{Attributes, Property, ScalarType};
use slicekit_core::mesh::Topology;
use slicekit_core::segment;
use slicekit_core::{msp, sdf};
use std::path::PathBuf;
use std::time::Instant;

/// The bundled default mesh: CGAL's triceratops (CC0; see assets/LICENSE-triceratops.txt).
pub const TRICERATOPS_OFF: &[u8] = include_bytes!("../../../assets/triceratops.off");

#[derive(Args)]
pub struct DemoArgs {
    /// Folder for the result files (default: slicekit-demo/ in the current folder).
    #[arg(short, long, default_value = "slicekit-demo")]
    pub output: PathBuf,
}

pub fn run(a: DemoArgs) -> CliResult {
    let l = io::load_bytes(TRICERATOPS_OFF, Format::Off)?;
    let topo = Topology::new(&l.mesh);
    topo.require_closed_manifold()?;
    let dir = &a.output;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;

    let t = Instant::now();
    let field = msp::compute(&l.mesh, &topo, &msp::Params::default(), None)?;
    let t_msp = t.elapsed().as_secs_f64();
    write_field(&dir.join("triceratops_msp.ply"), &l.mesh, &field, "msp")?;
    write_field(&dir.join("triceratops_msp.csv"), &l.mesh, &field, "msp")?;

    let t = Instant::now();
    let refined = msp::compute(
        &l.mesh,
        &topo,
        &msp::Params {
            refine: true,
            ..Default::default()
        },
        None,
    )?;
    let t_ref = t.elapsed().as_secs_f64();
    write_field(
        &dir.join("triceratops_msp_refined.ply"),
        &l.mesh,
        &refined,
        "msp",
    )?;

    let t = Instant::now();
    let sdf = sdf::compute(&l.mesh, &topo, &sdf::Params::default(), None)?;
    let t_sdf = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let seg = segment::segment(
        &l.mesh,
        &topo,
        Some(&field.values()),
        &segment::Params::default(),
    )?;
    let t_seg = t.elapsed().as_secs_f64();
    let finest: Vec<u32> = seg.finest().to_vec();
    let mut seg_attrs = Attributes::default();
    seg_attrs.face.push(Property::new(
        "segment",
        ScalarType::I32,
        finest.iter().map(|&x| x as f64).collect(),
    ));
    seg_attrs.face.extend(label_colors(&finest));
    io::write_mesh(&dir.join("triceratops_segments.ply"), &l.mesh, &seg_attrs)?;

    for (name, attrs) in [
        ("triceratops_msp.png", field_attributes(&field, "msp")),
        (
            "triceratops_msp_refined.png",
            field_attributes(&refined, "msp"),
        ),
        ("triceratops_segments.png", seg_attrs),
    ] {
        io::write_atomic(&dir.join(name), &render_png(&l.mesh, &attrs, 700, None)?)?;
    }

    let t = Instant::now();
    let skel = slicekit_core::skeleton::skeletonize(&l.mesh, &topo, &Default::default(), None)?;
    let t_skel = t.elapsed().as_secs_f64();
    io::write_atomic(
        &dir.join("triceratops_skeleton.json"),
        serde_json::to_string(&skel)?.as_bytes(),
    )?;
    io::write_atomic(
        &dir.join("triceratops_skeleton.obj"),
        crate::skeleton_cmd::obj_text(&skel).as_bytes(),
    )?;
    // Surface coloured by the branch of each vertex's node.
    let mut branch_of = vec![0u32; skel.nodes.len()];
    for (b, chain) in skel.branches.iter().enumerate().rev() {
        for &n in chain {
            branch_of[n as usize] = b as u32;
        }
    }
    let labels: Vec<u32> = skel
        .vertex_to_node
        .iter()
        .map(|&n| branch_of[n as usize])
        .collect();
    let mut sk_attrs = Attributes::default();
    sk_attrs.vertex.extend(label_colors(&labels));
    io::write_mesh(
        &dir.join("triceratops_skeleton_regions.ply"),
        &l.mesh,
        &sk_attrs,
    )?;
    io::write_atomic(
        &dir.join("triceratops_skeleton_regions.png"),
        &render_png(&l.mesh, &sk_attrs, 700, None)?,
    )?;
    // The skeleton itself over the faded surface, as computed and with its
    // chains retraced (`skeleton --retrace`).
    let retraced = slicekit_core::skeleton::skeletonize(
        &l.mesh,
        &topo,
        &slicekit_core::skeleton::Params {
            retrace: true,
            ..Default::default()
        },
        None,
    )?;
    for (name, s) in [
        ("triceratops_skeleton.png", &skel),
        ("triceratops_skeleton_retraced.png", &retraced),
    ] {
        let overlay = Overlay {
            points: s
                .nodes
                .iter()
                .map(|n| slicekit_core::mesh::Vec3::from_array(n.p))
                .collect(),
            edges: s.edges.clone(),
        };
        io::write_atomic(
            &dir.join(name),
            &render_png_with(
                &l.mesh,
                &Attributes::default(),
                700,
                None,
                Some(&overlay),
                false,
            )?,
        )?;
    }

    let t = Instant::now();
    let simp = simplify_demo(&l.mesh, &topo, dir)?;
    let t_simp = t.elapsed().as_secs_f64();
    let holes = holes_demo(&l.mesh, dir)?;

    print_json(&json!({
        "simplification": {"report": simp, "time_s": t_simp},
        "hole_filling": holes,
        "skeleton": {"nodes": skel.nodes.len(), "branches": skel.branches.len(), "time_s": t_skel,
            "file": dir.join("triceratops_skeleton.json"), "obj": dir.join("triceratops_skeleton.obj"),
            "regions": dir.join("triceratops_skeleton_regions.ply")},
        "mesh": "triceratops (bundled, CC0, from CGAL's example data)",
        "info": info_json(&l, &topo),
        "msp": {"stats": stats(&field.values()), "time_s": t_msp, "file": dir.join("triceratops_msp.ply")},
        "msp_refined": {"stats": stats(&refined.values()), "time_s": t_ref, "file": dir.join("triceratops_msp_refined.ply")},
        "sdf": {"stats": stats(&sdf), "time_s": t_sdf},
        "segmentation": {"parts_per_level": (0..seg.levels.len()).map(|i| seg.parts(i)).collect::<Vec<_>>(), "time_s": t_seg,
            "file": dir.join("triceratops_segments.ply")},
        "pictures": [dir.join("triceratops_msp.png"), dir.join("triceratops_msp_refined.png"), dir.join("triceratops_segments.png"),
            dir.join("triceratops_simplified.png"), dir.join("triceratops_simplified_weighted.png"),
            dir.join("triceratops_skeleton_regions.png"), dir.join("triceratops_skeleton.png"),
            dir.join("triceratops_skeleton_retraced.png"), dir.join("triceratops_hole_fan.png"),
            dir.join("triceratops_hole_refined.png"), dir.join("sphere_cap_fan.png"), dir.join("sphere_cap_refined.png")],
        "next": "look at the .png pictures, or open the .ply files (and the skeleton's .obj) in MeshLab or Blender: MSP colours run blue (thin) to red (thick)",
    }))
}

/// The centroid of face `f`.
fn centroid(mesh: &slicekit_core::Mesh, f: usize) -> slicekit_core::mesh::Vec3 {
    mesh.corners(f).iter().sum::<slicekit_core::mesh::Vec3>() / 3.0
}

/// Two holes closed by a fan and by a refined patch, pictured with their
/// edges (patch faces orange): one cut in the triceratops' flank facing the
/// viewer (the faces within 6 % of the diagonal of the vertex there; the
/// picture shows its neighbourhood) and a sphere's cap (seen from the side).
fn holes_demo(mesh: &slicekit_core::Mesh, dir: &std::path::Path) -> CliResult<serde_json::Value> {
    use slicekit_core::mesh::{geometry, shapes, Vec3};
    let (lo, hi) = geometry::bounds(&mesh.positions);
    let ext = hi - lo;
    // The render's default view looks along the thinnest axis, from its + side.
    let axis = (0..3)
        .min_by(|&a, &b| ext[a].total_cmp(&ext[b]))
        .unwrap_or(0);
    // The surface point nearest to a point far out from the box's centre
    // along that axis: the flank facing the viewer.
    let mut out_there = 0.5 * (lo + hi);
    out_there[axis] += 2.0 * ext[axis];
    let centre = mesh.positions[(0..mesh.n_vertices())
        .min_by(|&a, &b| {
            (mesh.positions[a].distance(out_there))
                .total_cmp(&mesh.positions[b].distance(out_there))
        })
        .unwrap_or(0)];
    let r = 0.06 * ext.length();
    let (flank, _) = mesh.select_faces(|f| centroid(mesh, f).distance(centre) >= r);
    let mut out = serde_json::Map::new();
    out.insert(
        "triceratops".into(),
        patch_pictures(
            &flank,
            dir,
            "triceratops_hole",
            ["x", "y", "z"][axis],
            Some((centre, 2.5 * r)),
        )?,
    );
    let sphere = shapes::icosphere(1.0, 3);
    let (capless, _) = sphere.select_faces(|f| centroid(&sphere, f).distance(Vec3::Z) >= 0.75);
    out.insert(
        "sphere".into(),
        patch_pictures(&capless, dir, "sphere_cap", "-y", None)?,
    );
    Ok(serde_json::Value::Object(out))
}

/// Fills the holes of `holed` with each patch and writes `{name}_fan.png`
/// and `{name}_refined.png` (the faces within `crop`, if given).
fn patch_pictures(
    holed: &slicekit_core::Mesh,
    dir: &std::path::Path,
    name: &str,
    view: &str,
    crop: Option<(slicekit_core::mesh::Vec3, f64)>,
) -> CliResult<serde_json::Value> {
    use slicekit_core::mesh::{fill_holes_with, geometry, FillParams, Patch};
    let topo = Topology::new(holed);
    let mut out = serde_json::Map::new();
    out.insert("hole_edges".into(), json!(topo.boundary_edges.len()));
    for (kind, patch) in [("fan", Patch::Fan), ("refined", Patch::Refined)] {
        let params = FillParams {
            max_edges: 1000,
            patch,
            max_area_fraction: f64::INFINITY,
        };
        let (filled, rep) = fill_holes_with(holed, &topo, &params);
        let (local, kept) = filled
            .select_faces(|f| crop.is_none_or(|(p, d)| centroid(&filled, f).distance(p) <= d));
        let patch_face: Vec<bool> = kept
            .iter()
            .map(|&f| filled.face_origin[f] == u32::MAX)
            .collect();
        let mut attrs = Attributes::default();
        for (channel, (plain, hot)) in
            ["red", "green", "blue"]
                .iter()
                .zip([(200.0, 245.0), (200.0, 150.0), (205.0, 60.0)])
        {
            attrs.face.push(Property::new(
                *channel,
                ScalarType::U8,
                patch_face
                    .iter()
                    .map(|&p| if p { hot } else { plain })
                    .collect(),
            ));
        }
        let picture = dir.join(format!("{name}_{kind}.png"));
        io::write_atomic(
            &picture,
            &render_png_with(&local, &attrs, 500, Some(view), None, true)?,
        )?;
        let min_angle =
            geometry::smallest_angle(&filled, holed.n_faces()..filled.n_faces()).to_degrees();
        out.insert(
            kind.into(),
            json!({"faces_added": rep.faces_added, "vertices_added": rep.vertices_added,
                "min_angle_deg": min_angle, "picture": picture}),
        );
    }
    Ok(serde_json::Value::Object(out))
}

/// The 8 % QEM mesh, unweighted and with the front 20 % of the vertices
/// (along x) weighted ω = 3 (exact schedule); region faces drawn red.
fn simplify_demo(
    mesh: &slicekit_core::Mesh,
    topo: &Topology,
    dir: &std::path::Path,
) -> CliResult<serde_json::Value> {
    use slicekit_core::simplify::{self, Input, Params, Schedule};
    let input = Input::new(mesh, topo);
    let params = Params::default();
    let base = simplify::build(&input, &params, None)?;
    let mut xs: Vec<f64> = mesh.positions.iter().map(|p| p.x).collect();
    xs.sort_by(f64::total_cmp);
    let cut = xs[xs.len() * 4 / 5];
    let region: Vec<bool> = mesh.positions.iter().map(|p| p.x >= cut).collect();
    let target = mesh.n_faces() / 12;
    let (weighted, info) = simplify::uniform(
        &input,
        &params,
        &base,
        &region,
        3.0,
        Schedule::Exact { faces: target },
        None,
    )?;
    let plain = base.extract(base.steps_for_faces(target));
    let heavy = weighted.extract(weighted.len());
    let mut report = Vec::new();
    for (name, ex) in [
        ("triceratops_simplified", &plain),
        ("triceratops_simplified_weighted", &heavy),
    ] {
        let in_r: Vec<bool> = ex.orig_id.iter().map(|&v| region[v as usize]).collect();
        let red: Vec<f64> = ex
            .mesh
            .triangles
            .iter()
            .map(|t| {
                if t.iter().all(|&v| in_r[v as usize]) {
                    220.0
                } else {
                    170.0
                }
            })
            .collect();
        let other: Vec<f64> = red
            .iter()
            .map(|&r| if r > 200.0 { 60.0 } else { 170.0 })
            .collect();
        let mut attrs = Attributes::default();
        attrs.face.push(Property::new("red", ScalarType::U8, red));
        attrs
            .face
            .push(Property::new("green", ScalarType::U8, other.clone()));
        attrs
            .face
            .push(Property::new("blue", ScalarType::U8, other));
        attrs.vertex.push(Property::new(
            "orig_id",
            ScalarType::I32,
            ex.orig_id.iter().map(|&v| v as f64).collect(),
        ));
        io::write_mesh(&dir.join(format!("{name}.ply")), &ex.mesh, &attrs)?;
        io::write_atomic(
            &dir.join(format!("{name}.png")),
            &render_png(&ex.mesh, &attrs, 700, None)?,
        )?;
        report.push(json!({"file": dir.join(format!("{name}.ply")), "faces": ex.mesh.n_faces(), "vertices": ex.mesh.n_vertices(),
            "region_vertices": in_r.iter().filter(|&&r| r).count()}));
    }
    Ok(json!({"target_faces": target, "omega": 3.0, "region": info, "meshes": report}))
}
