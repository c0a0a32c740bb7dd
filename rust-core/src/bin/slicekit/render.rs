//! `slicekit render`: a quick PNG preview of a mesh with its vertex or face
//! colours (the `red`/`green`/`blue` properties our PLY outputs carry).
//! Orthographic view along the bounding box's thinnest axis, z-buffer,
//! Lambert shading, 2× supersampling. With a skeleton (`--skeleton`, the
//! JSON of `slicekit skeleton -o`), the surface is faded and the skeleton
//! drawn over it (x-ray): edges as lines, junctions and tips as dots.

use crate::input::load;
use crate::CliResult;
use clap::Args;
use slicekit_core::mesh::{geometry, Vec3};
use std::path::PathBuf;

#[derive(Args)]
pub struct RenderArgs {
    /// Mesh (a .ply with colours from `msp`, `sdf` or `segment`; grey otherwise).
    pub mesh: PathBuf,
    /// Output PNG.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Image width in pixels (height follows the mesh's aspect).
    #[arg(long, default_value_t = 800)]
    pub width: u32,
    /// View axis: x, y, z, or the negation (-x …); default: the thinnest axis.
    #[arg(long, allow_hyphen_values = true)]
    pub view: Option<String>,
    /// Draw the mesh's edges (a wireframe over the shading, hidden lines removed).
    #[arg(long)]
    pub edges: bool,
    /// A skeleton JSON (`slicekit skeleton -o`) to draw over the faded surface.
    #[arg(long)]
    pub skeleton: Option<PathBuf>,
}

/// A curve skeleton to draw: node positions and edges.
pub struct Overlay {
    pub points: Vec<Vec3>,
    pub edges: Vec<[u32; 2]>,
}

impl Overlay {
    /// From the skeleton JSON (`nodes[].p`, `edges`), with every index checked.
    pub fn from_json(text: &str) -> CliResult<Overlay> {
        #[derive(serde::Deserialize)]
        struct Node {
            p: [f64; 3],
        }
        #[derive(serde::Deserialize)]
        struct Skel {
            nodes: Vec<Node>,
            edges: Vec<[u32; 2]>,
        }
        let s: Skel = serde_json::from_str(text)
            .map_err(|e| format!("not a skeleton JSON (nodes[].p, edges): {e}"))?;
        let n = s.nodes.len();
        if let Some(e) = s.edges.iter().find(|e| e.iter().any(|&i| i as usize >= n)) {
            return Err(format!("skeleton edge {e:?} names a node beyond the {n} nodes").into());
        }
        let points: Vec<Vec3> = s.nodes.iter().map(|n| Vec3::from_array(n.p)).collect();
        if points.iter().any(|p| !p.is_finite()) {
            return Err("skeleton node with a non-finite position".into());
        }
        Ok(Overlay {
            points,
            edges: s.edges,
        })
    }
}

pub fn run(a: RenderArgs) -> CliResult {
    if !crate::output::has_ext(&a.output, "png") {
        let o = a.output.display();
        return Err(format!("-o {o}: the picture is written there as PNG; name it .png").into());
    }
    let l = load(&a.mesh)?;
    let overlay = match &a.skeleton {
        Some(p) => {
            // io's reader: it names the path and gunzips (`skeleton -o k.json.gz`).
            let bytes = slicekit_core::io::read_file_bytes(p)?;
            let text = String::from_utf8(bytes).map_err(|e| format!("{}: {e}", p.display()))?;
            Some(Overlay::from_json(&text).map_err(|e| format!("{}: {e}", p.display()))?)
        }
        None => None,
    };
    let bytes = render_png_with(
        &l.mesh,
        &l.attributes,
        a.width,
        a.view.as_deref(),
        overlay.as_ref(),
        a.edges,
    )?;
    slicekit_core::io::write_atomic(&a.output, &bytes)?;
    Ok(())
}

/// Renders a mesh with its colour properties to PNG bytes.
pub fn render_png(
    m: &slicekit_core::Mesh,
    attributes: &slicekit_core::io::Attributes,
    width: u32,
    view: Option<&str>,
) -> CliResult<Vec<u8>> {
    render_png_with(m, attributes, width, view, None, false)
}

/// [`render_png`], with a skeleton drawn over the faded surface and, with
/// `edges`, the visible edges drawn dark.
#[allow(clippy::needless_range_loop)]
pub fn render_png_with(
    m: &slicekit_core::Mesh,
    attributes: &slicekit_core::io::Attributes,
    width: u32,
    view: Option<&str>,
    overlay: Option<&Overlay>,
    edges: bool,
) -> CliResult<Vec<u8>> {
    if !(16..=8192).contains(&width) {
        return Err("--width must be in 16..=8192".into());
    }
    let (lo, hi) = geometry::bounds(&m.positions);
    let ext = hi - lo;
    let (axis, sign) = match view {
        None => (
            if ext.x <= ext.y && ext.x <= ext.z {
                0
            } else if ext.y <= ext.z {
                1
            } else {
                2
            },
            1.0,
        ),
        Some(v) => {
            let s = if v.starts_with('-') { -1.0 } else { 1.0 };
            match v.trim_start_matches('-') {
                "x" => (0, s),
                "y" => (1, s),
                "z" => (2, s),
                _ => return Err(format!("--view {v}: use x, y, z, -x, -y or -z").into()),
            }
        }
    };
    // screen axes: the other two, with "up" the larger-index one
    let (u_ax, v_ax) = match axis {
        0 => (2, 1),
        1 => (0, 2),
        _ => (0, 1),
    };
    let (uw, vh) = (ext[u_ax].max(1e-12), ext[v_ax].max(1e-12));
    let ss = 2u32;
    let w = width * ss;
    let h = ((width as f64 * vh / uw).round() as u32).clamp(16, 8192) * ss;
    let scale = 0.92 * (w as f64 / uw).min(h as f64 / vh);
    let (cu, cv) = (0.5 * (lo[u_ax] + hi[u_ax]), 0.5 * (lo[v_ax] + hi[v_ax]));
    let proj = |p: Vec3| {
        let x = (p[u_ax] - cu) * scale * sign + w as f64 / 2.0;
        let y = h as f64 / 2.0 - (p[v_ax] - cv) * scale;
        (x, y, p[axis] * sign)
    };
    let color = |name: &str| attributes.vertex_property(name).map(|p| &p.values);
    let (vr, vg, vb) = (color("red"), color("green"), color("blue"));
    let face = |name: &str| attributes.face_property(name).map(|p| &p.values);
    let (fr, fg, fb) = (face("red"), face("green"), face("blue"));
    let mut depth = vec![f64::NEG_INFINITY; (w * h) as usize];
    let mut img = vec![[255u8, 255, 255]; (w * h) as usize];
    let mut view_dir = Vec3::ZERO;
    view_dir[axis] = sign;
    for (f, t) in m.triangles.iter().enumerate() {
        let p = t.map(|v| proj(m.positions[v as usize]));
        let n = geometry::face_normal_raw(m, f).normalize_or_zero();
        let shade = 0.3 + 0.7 * n.dot(view_dir).abs();
        let base = |v: usize| -> [f64; 3] {
            if let (Some(r), Some(g), Some(b)) = (fr, fg, fb) {
                [r[f], g[f], b[f]]
            } else if let (Some(r), Some(g), Some(b)) = (vr, vg, vb) {
                [r[v], g[v], b[v]]
            } else {
                [200.0, 200.0, 205.0]
            }
        };
        let c = t.map(|v| base(v as usize));
        let (minx, maxx) = (
            p.iter().map(|q| q.0).fold(f64::INFINITY, f64::min),
            p.iter().map(|q| q.0).fold(f64::NEG_INFINITY, f64::max),
        );
        let (miny, maxy) = (
            p.iter().map(|q| q.1).fold(f64::INFINITY, f64::min),
            p.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max),
        );
        let area = (p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[2].0 - p[0].0) * (p[1].1 - p[0].1);
        if area.abs() < 1e-12 {
            continue;
        }
        // Side lengths opposite each corner (pixels): a barycentric weight
        // times |area| / that length is the distance to the side.
        let side = |a: usize, b: usize| (p[a].0 - p[b].0).hypot(p[a].1 - p[b].1).max(1e-12);
        let sides = [side(1, 2), side(2, 0), side(0, 1)];
        for y in (miny.floor().max(0.0) as u32)..=(maxy.ceil().min(h as f64 - 1.0) as u32) {
            for x in (minx.floor().max(0.0) as u32)..=(maxx.ceil().min(w as f64 - 1.0) as u32) {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let e = |a: (f64, f64, f64), b: (f64, f64, f64)| {
                    (b.0 - a.0) * (py - a.1) - (px - a.0) * (b.1 - a.1)
                };
                let (w0, w1, w2) = (
                    e(p[1], p[2]) / area,
                    e(p[2], p[0]) / area,
                    e(p[0], p[1]) / area,
                );
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * p[0].2 + w1 * p[1].2 + w2 * p[2].2;
                let i = (y * w + x) as usize;
                if z > depth[i] {
                    depth[i] = z;
                    let mix = |k: usize| {
                        ((w0 * c[0][k] + w1 * c[1][k] + w2 * c[2][k]) * shade).clamp(0.0, 255.0)
                            as u8
                    };
                    img[i] = [mix(0), mix(1), mix(2)];
                    let d = (w0 / sides[0]).min(w1 / sides[1]).min(w2 / sides[2]) * area.abs();
                    if edges && d < 0.75 * ss as f64 {
                        img[i] = img[i].map(|c| (c as f64 * 0.3) as u8);
                    }
                }
            }
        }
    }
    if let Some(o) = overlay {
        draw_overlay(&mut img, &depth, (w, h), ss as f64, o, |p| {
            let q = proj(p);
            (q.0, q.1)
        });
    }
    // 2×2 box filter
    let (ow, oh) = (w / ss, h / ss);
    let mut out = Vec::with_capacity((ow * oh * 3) as usize);
    for y in 0..oh {
        for x in 0..ow {
            for k in 0..3 {
                let mut s = 0u32;
                for dy in 0..ss {
                    for dx in 0..ss {
                        s += img[((y * ss + dy) * w + x * ss + dx) as usize][k] as u32;
                    }
                }
                out.push((s / (ss * ss)) as u8);
            }
        }
    }
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, ow, oh);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.write_header()?.write_image_data(&out)?;
    }
    Ok(bytes)
}

/// Fades the covered pixels towards white, then draws the skeleton's edges
/// (dark lines) and its junctions (red) and tips (orange) as dots, in
/// supersampled pixels (`ss` per output pixel).
fn draw_overlay(
    img: &mut [[u8; 3]],
    depth: &[f64],
    (w, h): (u32, u32),
    ss: f64,
    o: &Overlay,
    proj: impl Fn(Vec3) -> (f64, f64),
) {
    for (px, d) in img.iter_mut().zip(depth) {
        if d.is_finite() {
            *px = px.map(|c| ((c as u16 + 2 * 255) / 3) as u8);
        }
    }
    let pts: Vec<(f64, f64)> = o.points.iter().map(|&p| proj(p)).collect();
    let mut degree = vec![0usize; pts.len()];
    for e in &o.edges {
        degree[e[0] as usize] += 1;
        degree[e[1] as usize] += 1;
    }
    // Every pixel within `r` of the segment a–b gets `color`.
    let mut stamp = |a: (f64, f64), b: (f64, f64), r: f64, color: [u8; 3]| {
        let (x0, x1) = (a.0.min(b.0) - r, a.0.max(b.0) + r);
        let (y0, y1) = (a.1.min(b.1) - r, a.1.max(b.1) + r);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let l2 = dx * dx + dy * dy;
        for y in (y0.floor().max(0.0) as u32)..=(y1.ceil().min(h as f64 - 1.0).max(0.0) as u32) {
            for x in (x0.floor().max(0.0) as u32)..=(x1.ceil().min(w as f64 - 1.0).max(0.0) as u32)
            {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let t = if l2 > 0.0 {
                    (((px - a.0) * dx + (py - a.1) * dy) / l2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (qx, qy) = (a.0 + t * dx - px, a.1 + t * dy - py);
                if qx * qx + qy * qy <= r * r {
                    img[(y * w + x) as usize] = color;
                }
            }
        }
    };
    for e in &o.edges {
        stamp(
            pts[e[0] as usize],
            pts[e[1] as usize],
            1.2 * ss,
            [30, 30, 60],
        );
    }
    for (i, &p) in pts.iter().enumerate() {
        match degree[i] {
            1 => stamp(p, p, 3.0 * ss, [240, 140, 20]),
            d if d >= 3 => stamp(p, p, 3.5 * ss, [210, 30, 40]),
            _ => {}
        }
    }
}
