"""The SliceKit MeshLab plugin, headless: every filter inside pymeshlab 2025.7
(MeshLab 2025.07) compared with the CLI on the same files, bad input, and one
.mlx script through Debian 12's meshlabserver 2020.09 under Xvfb.

Run: target/mlenv/bin/python -m pytest -q meshlab_plugin/tests (tests/run_all.sh does).
Builds the plugins first (meshlab_plugin/build.sh; seconds when up to date).
"""

import csv
import gzip
import json
import os
import shutil
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

pymeshlab = pytest.importorskip("pymeshlab")

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT.parent / "shared" / "data"
CLI = ROOT / "target" / "release" / "slicekit"
TRICERATOPS = ROOT / "rust-core" / "assets" / "triceratops.off"
HUMAN = DATA / "psb" / "off" / "1.off"  # closed, genus 0, 9408 faces
CUP = DATA / "psb" / "off" / "21.off"  # closed, genus 1, 30396 faces


def build(version):
    out = subprocess.run(
        ["bash", str(ROOT / "meshlab_plugin" / "build.sh"), version], capture_output=True, text=True, check=False
    )
    assert out.returncode == 0, out.stderr
    return Path(out.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="session")
def plugin():
    so = build("2025.07")
    before = pymeshlab.plugin_number()
    pymeshlab.load_plugin(str(so))
    assert pymeshlab.plugin_number() == before + 1
    return so


def cli(*args):
    out = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    return out.stdout


def read_csv(path):
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def load(path):
    if not Path(path).exists():
        pytest.skip(f"SKIP: {path} missing (../shared/data beside the checkout)")
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(path))
    return ms


@pytest.mark.parametrize("mesh", [TRICERATOPS, HUMAN], ids=["triceratops", "psb-1"])
def test_msp_equals_the_cli(plugin, mesh, tmp_path):
    ms = load(mesh)
    r = ms.apply_filter("compute_minimum_slice_perimeter", slices=8)
    assert r["vertices"] == ms.current_mesh().vertex_number() and r["min"] > 0
    q = ms.current_mesh().vertex_scalar_array()
    normal = ms.current_mesh().vertex_custom_point_attribute_matrix("msp_slice_normal")
    dev = ms.current_mesh().vertex_custom_scalar_attribute_array("msp_deviation")
    cli("msp", mesh, "-o", tmp_path / "msp.csv")
    ref = read_csv(tmp_path / "msp.csv")
    assert len(ref["msp"]) == len(q)
    assert np.max(np.abs(q - ref["msp"]) / ref["msp"]) <= 1e-6
    assert np.max(np.abs(dev - ref["dev"])) <= 1e-6
    assert np.max(np.abs(normal - np.stack([ref["nx"], ref["ny"], ref["nz"]], 1))) <= 1e-6
    # The quality ramp coloured the vertices: the smallest MSP and the largest differ.
    colors = ms.current_mesh().vertex_color_matrix()
    assert not np.allclose(colors[np.argmin(q)], colors[np.argmax(q)])


def test_cli_ply_outputs_open_with_their_values_as_meshlab_quality(tmp_path):
    """`msp`, `sdf`, `segment -o x.ply` and `skeleton --regions x.ply` also write their values as
    `quality`, which MeshLab reads into vertex / face quality for its own filters (pymeshlab
    drops the other properties)."""
    cli("msp", TRICERATOPS, "-o", tmp_path / "msp.ply", "--json")
    cli("msp", TRICERATOPS, "-o", tmp_path / "msp.csv")
    cli("sdf", TRICERATOPS, "-o", tmp_path / "sdf.ply")
    cli("sdf", TRICERATOPS, "-o", tmp_path / "sdf.csv")
    cli("segment", TRICERATOPS, "-o", tmp_path / "seg.ply")
    cli("segment", TRICERATOPS, "-o", tmp_path / "seg.seg")
    for name, column in (("msp", "msp"), ("sdf", "sdf")):
        ms = load(tmp_path / f"{name}.ply")
        ref = read_csv(tmp_path / f"{name}.csv")[column]
        q = ms.current_mesh().vertex_scalar_array()
        assert ms.current_mesh().has_vertex_color() and len(q) == len(ref)
        assert np.max(np.abs(q - ref) / ref) <= 1e-6  # stored as float
    ms = load(tmp_path / "seg.ply")
    labels = np.loadtxt(tmp_path / "seg.seg", dtype=int)
    assert np.array_equal(ms.current_mesh().face_scalar_array().astype(int), labels)
    # The skeleton's regions: each vertex's branch (-1 at a junction) as vertex quality.
    cli("skeleton", TRICERATOPS, "-o", tmp_path / "sk.json", "--regions", tmp_path / "regions.ply")
    ref = json.loads((tmp_path / "sk.json").read_text())
    deg = np.bincount(np.array(ref["edges"]).ravel(), minlength=len(ref["nodes"]))
    node_branch = np.full(len(deg), -1)
    for b, chain in enumerate(ref["branches"]):
        node_branch[[x for x in chain if deg[x] <= 2]] = b
    ms = load(tmp_path / "regions.ply")
    want = node_branch[np.array(ref["vertex_to_node"])]
    assert np.array_equal(ms.current_mesh().vertex_scalar_array().astype(int), want)


def test_refined_msp_equals_the_cli(plugin, tmp_path):
    ms = load(TRICERATOPS)
    ms.apply_filter("compute_minimum_slice_perimeter", slices=6, refine=True)
    cli("msp", TRICERATOPS, "--slices", 6, "--refine", "-o", tmp_path / "msp.csv")
    ref = read_csv(tmp_path / "msp.csv")["msp"]
    assert np.max(np.abs(ms.current_mesh().vertex_scalar_array() - ref) / ref) <= 1e-6
    # The evenly spaced arc search (RefineSearch = 1) reaches the library as such.
    ms = load(TRICERATOPS)
    ms.apply_filter("compute_minimum_slice_perimeter", slices=6, refine=True, refinesearch=1)
    cli("msp", TRICERATOPS, "--slices", 6, "--refine", "--refine-search", "scan", "-o", tmp_path / "scan.csv")
    scan = read_csv(tmp_path / "scan.csv")["msp"]
    assert np.max(np.abs(ms.current_mesh().vertex_scalar_array() - scan) / scan) <= 1e-6
    assert np.max(np.abs(scan - ref) / ref) > 1e-6


def test_sdf_equals_the_cli(plugin, tmp_path):
    ms = load(HUMAN)
    r = ms.apply_filter("compute_shape_diameter_function_slicekit")
    q = ms.current_mesh().vertex_scalar_array()
    cli("sdf", HUMAN, "-o", tmp_path / "sdf.csv")
    ref = read_csv(tmp_path / "sdf.csv")["sdf"]
    hit = np.isfinite(ref)
    assert r["no_hit"] == np.count_nonzero(~hit)
    assert np.max(np.abs(q[hit] - ref[hit]) / ref[hit]) <= 1e-6


@pytest.mark.parametrize("mesh", [TRICERATOPS, HUMAN], ids=["triceratops", "psb-1"])
def test_segmentation_equals_the_cli_at_every_level(plugin, mesh, tmp_path):
    ms = load(mesh)
    r = ms.apply_filter("msp_hierarchical_segmentation", levels=3)
    m = ms.current_mesh()
    finest = m.face_scalar_array().astype(int)
    cli("segment", mesh, "--levels", 3, "--all-levels", tmp_path)
    n_levels = int(r["levels"])
    assert n_levels >= 1 and r["unlabelled_faces"] == 0
    for level in range(1, n_levels + 1):
        ref = np.loadtxt(tmp_path / f"level{level}.seg", dtype=int)
        ours = m.face_custom_scalar_attribute_array(f"segment_level_{level}").astype(int)
        assert np.array_equal(ours, ref), f"level {level}"
        assert r[f"parts_level_{level}"] == ref.max() + 1
    assert np.array_equal(finest, np.loadtxt(tmp_path / f"level{n_levels}.seg", dtype=int))
    assert r["parts"] == finest.max() + 1
    # One colour per segment.
    colors = m.face_color_matrix()
    firsts = [np.flatnonzero(finest == k)[0] for k in range(int(r["parts"]))]
    assert len({tuple(np.round(colors[i], 4)) for i in firsts}) == len(firsts)
    # A coarser level on request.
    ms.apply_filter("msp_hierarchical_segmentation", levels=3, level=1)
    assert np.array_equal(m.face_scalar_array().astype(int), np.loadtxt(tmp_path / "level1.seg", dtype=int))


def test_segmentation_options_equal_the_cli(plugin, tmp_path):
    ms = load(TRICERATOPS)
    r = ms.apply_filter("msp_hierarchical_segmentation", levels=3, bodyandlimbs=False, coarsestep=0.0, sliceclosing=False)
    m = ms.current_mesh()
    cli("segment", TRICERATOPS, "--levels", 3, "--no-limbs", "--coarse-step", 0, "--no-slice-closing", "--all-levels", tmp_path)
    cli("segment", TRICERATOPS, "--levels", 3, "--all-levels", tmp_path / "default")
    for level in range(1, int(r["levels"]) + 1):
        ref = np.loadtxt(tmp_path / f"level{level}.seg", dtype=int)
        assert np.array_equal(m.face_custom_scalar_attribute_array(f"segment_level_{level}").astype(int), ref), f"level {level}"
    # The switches change level 1 of this mesh: they reach the core.
    assert not np.array_equal(np.loadtxt(tmp_path / "level1.seg"), np.loadtxt(tmp_path / "default" / "level1.seg"))
    # Level 1 from the finest level itself (no second area fraction).
    ms.apply_filter("msp_hierarchical_segmentation", levels=3, level=1, coarseareafraction=0.0)
    cli("segment", TRICERATOPS, "--levels", 3, "--coarse-area-fraction", 0, "--all-levels", tmp_path / "caf0")
    assert np.array_equal(m.face_scalar_array().astype(int), np.loadtxt(tmp_path / "caf0" / "level1.seg", dtype=int))


@pytest.mark.parametrize("mesh,genus", [(HUMAN, 0), (CUP, 1)], ids=["psb-1", "psb-21-cup"])
def test_skeleton_layer_equals_the_cli(plugin, mesh, genus, tmp_path):
    ms = load(mesh)
    r = ms.apply_filter("msp_curve_skeleton")
    assert ms.mesh_number() == 2
    node_of = ms.current_mesh().vertex_scalar_array().astype(int)
    cli("skeleton", mesh, "-o", tmp_path / "sk.json", "--obj", tmp_path / "sk.obj")
    ref = json.loads((tmp_path / "sk.json").read_text())
    assert np.array_equal(node_of, ref["vertex_to_node"])
    # The CLI's OBJ opens in MeshLab with every edge: MeshLab reads two vertices of an `l`.
    obj = load(tmp_path / "sk.obj")  # kept: a mesh is a view into its MeshSet
    assert (obj.current_mesh().vertex_number(), obj.current_mesh().edge_number()) == (len(ref["nodes"]), len(ref["edges"]))
    assert (r["nodes"], r["edges"], r["branches"]) == (len(ref["nodes"]), len(ref["edges"]), len(ref["branches"]))
    # The skeleton-to-surface map by branch: each vertex its node's branch (-1 at a junction),
    # a colour per branch, junction regions grey.
    deg = np.bincount(np.array(ref["edges"]).ravel(), minlength=len(ref["nodes"]))
    node_branch = np.full(len(deg), -1)
    for b, chain in enumerate(ref["branches"]):
        for x in chain:
            if deg[x] <= 2:
                node_branch[x] = b
    want = node_branch[np.array(ref["vertex_to_node"])]
    assert np.array_equal(ms.current_mesh().vertex_custom_scalar_attribute_array("skeleton_branch").astype(int), want)
    colour = {}
    for b, c in zip(want, map(tuple, ms.current_mesh().vertex_color_matrix())):
        colour.setdefault(b, set()).add(c)
    assert all(len(c) == 1 for c in colour.values()) and len(set().union(*colour.values())) == len(colour)
    if -1 in colour:
        assert np.allclose(next(iter(colour[-1]))[:3], 128 / 255, atol=0.01)
    ms.set_current_mesh(int(r["skeleton_layer"]))
    sk = ms.current_mesh()
    # The skeleton's nodes in their branch's colour, as its region on the surface.
    node_colour = [tuple(c) for c in sk.vertex_color_matrix()]
    assert all(node_colour[i] in colour.get(b, {node_colour[i]}) for i, b in enumerate(node_branch))
    assert len({node_colour[i] for i in np.nonzero(node_branch >= 0)[0]}) == len(set(node_branch[node_branch >= 0].tolist()))
    assert (sk.vertex_number(), sk.edge_number(), sk.face_number()) == (len(ref["nodes"]), len(ref["edges"]), 0)
    assert np.allclose(sk.vertex_matrix(), [n["p"] for n in ref["nodes"]], rtol=0, atol=1e-9)
    assert np.allclose(sk.vertex_scalar_array(), [n["r"] for n in ref["nodes"]], rtol=1e-9)
    edges = sk.edge_matrix()
    assert np.array_equal(np.sort(edges, 1), np.sort(np.array(ref["edges"]), 1))
    # Cycle rank of the skeleton graph = genus (E - V + components, one component).
    assert sk.edge_number() - sk.vertex_number() + 1 == genus
    # Chord deferral off (the thesis's swap order) reaches the core: the CLI's --chord 0 skeleton.
    ms = load(mesh)
    r0 = ms.apply_filter("msp_curve_skeleton", chordratio=0.0)
    cli("skeleton", mesh, "--chord", "0", "-o", tmp_path / "sk0.json")
    ref0 = json.loads((tmp_path / "sk0.json").read_text())
    assert np.array_equal(ms.current_mesh().vertex_scalar_array().astype(int), ref0["vertex_to_node"])
    assert r0["nodes"] == len(ref0["nodes"]) != len(ref["nodes"])
    # Every candidate back as a dense node: more nodes, the same branches.
    ms = load(mesh)
    r1 = ms.apply_filter("msp_curve_skeleton", nodefraction=1.0)
    assert r1["nodes"] > r["nodes"] and r1["branches"] == r["branches"]
    # A tip count instead of the threshold reaches the core: the CLI's --tips 3 skeleton.
    ms = load(mesh)
    ms.apply_filter("msp_curve_skeleton", tips=3)
    cli("skeleton", mesh, "--tips", 3, "-o", tmp_path / "sk3.json")
    ref3 = json.loads((tmp_path / "sk3.json").read_text())
    assert np.array_equal(ms.current_mesh().vertex_scalar_array().astype(int), ref3["vertex_to_node"])
    # One branch per limb reaches the core: the CLI's --parts skeleton.
    ms = load(mesh)
    ms.apply_filter("msp_curve_skeleton", parts=True)
    cli("skeleton", mesh, "--parts", "-o", tmp_path / "skp.json")
    refp = json.loads((tmp_path / "skp.json").read_text())
    assert np.array_equal(ms.current_mesh().vertex_scalar_array().astype(int), refp["vertex_to_node"])


def test_simplification_equals_the_cli(plugin, tmp_path):
    ms = load(HUMAN)
    r = ms.apply_filter("user_controllable_simplification", targetfacenum=2000)
    m = ms.current_mesh()
    assert (m.face_number(), r["faces"]) == (2000, 2000)
    cli("simplify", HUMAN, "--faces", 2000, "-o", tmp_path / "s.off")
    ref_set = load(tmp_path / "s.off")  # keep the MeshSet alive: meshes are views into it
    ref = ref_set.current_mesh()
    assert m.vertex_number() == ref.vertex_number()
    assert np.allclose(m.vertex_matrix(), ref.vertex_matrix(), rtol=0, atol=1e-6)
    assert np.array_equal(m.face_matrix(), ref.face_matrix())


def test_weighted_simplification_from_quality_equals_the_cli(plugin, tmp_path):
    ms = load(HUMAN)
    v = ms.current_mesh().vertex_matrix()
    # Quality = height; weights 1 (feet) .. 4 (head), as the plugin maps them.
    ms.apply_filter("compute_scalar_by_function_per_vertex", q="y")
    q = ms.current_mesh().vertex_scalar_array()
    w = 1 + (4 - 1) * (q - q.min()) / (q.max() - q.min())
    (tmp_path / "w.txt").write_text("\n".join(repr(float(x)) for x in w))
    r = ms.apply_filter("user_controllable_simplification", targetfacenum=1500, scheme=2, omegamax=4.0)
    cli("simplify", HUMAN, "--faces", 1500, "--weights", tmp_path / "w.txt", "-o", tmp_path / "s.off")
    ref_set = load(tmp_path / "s.off")  # keep the MeshSet alive: meshes are views into it
    ref = ref_set.current_mesh()
    m = ms.current_mesh()
    assert r["faces"] == 1500 and m.vertex_number() == ref.vertex_number()
    assert np.allclose(m.vertex_matrix(), ref.vertex_matrix(), rtol=0, atol=1e-6)
    # Quality followed the vertices: the top fifth of the body got more vertices than the bottom fifth.
    y = m.vertex_matrix()[:, 1]
    lo, hi = np.quantile(v[:, 1], [0.2, 0.8])
    assert np.count_nonzero(y > hi) > 1.5 * np.count_nonzero(y < lo)
    assert m.vertex_scalar_array().min() >= q.min() and m.vertex_scalar_array().max() <= q.max()


def test_uniform_selection_and_kho_garland(plugin, tmp_path):
    cond = "z > 0.5"  # the top fifth of the body
    plain = load(HUMAN)
    plain.apply_filter("compute_selection_by_condition_per_vertex", condselect=cond)
    plain.apply_filter("user_controllable_simplification", targetfacenum=1200)
    unweighted = np.count_nonzero(plain.current_mesh().vertex_selection_array())
    ms = load(HUMAN)
    ms.apply_filter("compute_selection_by_condition_per_vertex", condselect=cond)
    region = np.flatnonzero(ms.current_mesh().vertex_selection_array())
    (tmp_path / "region.txt").write_text("\n".join(map(str, region)))
    r = ms.apply_filter("user_controllable_simplification", targetfacenum=1200, scheme=1, omega=3.0)
    cli("simplify", HUMAN, "--faces", 1200, "--region", tmp_path / "region.txt", "--omega", 3, "-o", tmp_path / "s.off")
    ref_set = load(tmp_path / "s.off")  # keep the MeshSet alive: meshes are views into it
    ref = ref_set.current_mesh()
    m = ms.current_mesh()
    assert m.vertex_number() == ref.vertex_number()
    assert np.allclose(m.vertex_matrix(), ref.vertex_matrix(), rtol=0, atol=1e-6)
    # The selection follows its vertices; omega = 3 gives about 3x the region's vertices.
    assert r["region_kept"] == np.count_nonzero(m.vertex_selection_array())
    assert 2.7 <= r["region_kept"] / unweighted <= 3.3, (r["region_kept"], unweighted)
    ms2 = load(HUMAN)
    ms2.apply_filter("compute_scalar_by_function_per_vertex", q="x")
    r2 = ms2.apply_filter("user_controllable_simplification", targetfacenum=1200, scheme=3, omegamax=4.0)
    assert r2["faces"] == 1200


def test_attribute_metric_keeps_wedge_uvs(plugin):
    ms = load(HUMAN)
    v = ms.current_mesh().vertex_matrix()
    scale = np.ptp(v, 0).max()
    # A linear UV field u = x, v = y per vertex, copied onto the wedges.
    ms.apply_filter("compute_texcoord_by_function_per_vertex", u="x", v="y")
    ms.apply_filter("compute_texcoord_transfer_vertex_to_wedge")
    r = ms.apply_filter("user_controllable_simplification", targetfacenum=1000, metric=1)
    m = ms.current_mesh()
    assert r["faces"] == 1000 and m.has_wedge_tex_coord()
    wt = m.wedge_tex_coord_matrix().reshape(-1, 3, 2)
    pos = m.vertex_matrix()[m.face_matrix()]
    assert np.max(np.abs(wt - pos[:, :, :2])) <= 0.02 * scale


def test_bad_input_is_a_clear_error_and_changes_nothing(plugin):
    ms = load(TRICERATOPS)
    v, f = ms.current_mesh().vertex_matrix(), ms.current_mesh().face_matrix()
    cases = [
        ("open", pymeshlab.Mesh(v, f[1:]), "msp_curve_skeleton", "Close Holes"),
        ("point cloud", pymeshlab.Mesh(vertex_matrix=v), "compute_minimum_slice_perimeter", "no faces"),
        ("empty", None, "compute_minimum_slice_perimeter", "empty"),
        (
            "non-manifold",
            pymeshlab.Mesh(
                np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], float),
                np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]]),
            ),
            "msp_hierarchical_segmentation",
            "Repair non Manifold Edges",
        ),
        ("nan", pymeshlab.Mesh(np.where(np.arange(len(v))[:, None] == 5, np.nan, v), f), "compute_minimum_slice_perimeter", "non-finite"),
        ("absurd k", pymeshlab.Mesh(v, f), "compute_minimum_slice_perimeter", "slices"),
        ("absurd coarse step", pymeshlab.Mesh(v, f), "msp_hierarchical_segmentation", "coarse_step"),
        ("no selection", pymeshlab.Mesh(v, f), "user_controllable_simplification", "select"),
        ("attr without uv", pymeshlab.Mesh(v, f), "user_controllable_simplification", "UV"),
        ("negative tips", pymeshlab.Mesh(v, f), "msp_curve_skeleton", "tips"),
        ("negative max parts", pymeshlab.Mesh(v, f), "msp_hierarchical_segmentation", "MaxParts is -3"),
        ("negative k", pymeshlab.Mesh(v, f), "compute_minimum_slice_perimeter", "Slices is -1: must be in 1..64"),
        ("negative fill", pymeshlab.Mesh(v, f), "meshing_repair_for_slicekit", "FillHoles is -1"),
    ]
    kwargs = {"negative tips": {"tips": -2}, "negative max parts": {"maxparts": -3}, "negative k": {"slices": -1}, "negative fill": {"fillholes": -1}, "absurd k": {"slices": 1000}, "absurd coarse step": {"coarsestep": 1.5}, "no selection": {"scheme": 1, "targetfacenum": 100}, "attr without uv": {"metric": 1}}
    # pymeshlab 2025.7 crashes when a MeshSet whose filter raised is destroyed after
    # another MeshSet was made (any filter: meshing_surface_subdivision_loop on a
    # non-manifold mesh does it too), so every set lives until the end.
    sets = []
    for name, mesh, filt, words in cases:
        bad = pymeshlab.MeshSet()
        sets.append(bad)
        if mesh is None:  # everything deleted
            bad.load_new_mesh(str(TRICERATOPS))
            bad.apply_filter("set_selection_all")
            bad.apply_filter("meshing_remove_selected_vertices_and_faces")
        else:
            bad.add_mesh(mesh)
        before = (bad.current_mesh().vertex_number(), bad.current_mesh().face_number())
        q0 = bad.current_mesh().vertex_scalar_array().copy() if before[0] else None
        with pytest.raises(pymeshlab.PyMeshLabException) as e:
            bad.apply_filter(filt, **kwargs.get(name, {}))
        assert words.lower() in str(e.value).lower(), (name, str(e.value))
        assert "SliceKit: " in str(e.value), (name, str(e.value))
        assert (bad.current_mesh().vertex_number(), bad.current_mesh().face_number()) == before, name
        assert bad.mesh_number() == 1, name
        if q0 is not None:
            assert np.array_equal(bad.current_mesh().vertex_scalar_array(), q0, equal_nan=True), name
    # MeshLab (this process) keeps running and the plugin still works.
    assert ms.apply_filter("compute_minimum_slice_perimeter")["vertices"] == len(v)


def gunzipped(rel, tmp_path):
    src = DATA / rel
    if not src.exists():
        pytest.skip(f"SKIP: {src} missing (../shared/data beside the checkout)")
    out = tmp_path / Path(rel).name[: -len(".gz")]
    out.write_bytes(gzip.decompress(src.read_bytes()))
    return out


# MeshSets whose filter raised live to the end (see test_bad_input_is_a_clear_error_and_changes_nothing).
KEEP = []


@pytest.mark.parametrize(
    "rel,split,filled", [("models/dino_48k_vhacd.off.gz", 2, 0), ("poses/tosca_cat/cat0.off.gz", 0, 2)], ids=["dino", "cat0"]
)
def test_repair_makes_refused_data_meshes_usable_and_equals_the_cli(plugin, rel, split, filled, tmp_path):
    path = gunzipped(rel, tmp_path)
    ms = load(path)
    KEEP.append(ms)
    # Refused as they are (the dino's sheets touch at two edges, the cat has two open eyes),
    # with this filter named.
    with pytest.raises(pymeshlab.PyMeshLabException) as e:
        ms.apply_filter("msp_curve_skeleton")
    assert "Repair for SliceKit" in str(e.value), str(e.value)
    r = ms.apply_filter("meshing_repair_for_slicekit")
    assert r["changed"] == 1 and (r["vertices_split"], r["holes_filled"]) == (split, filled), r
    assert (r["non_manifold_edges_before"] > 0) == (split > 0), r
    assert (r["non_manifold_edges"], r["non_manifold_vertices"], r["boundary_edges"]) == (0, 0, 0), r
    assert (r["components"], r["genus"]) == (1, 0), r
    m = ms.current_mesh()
    assert (m.vertex_number(), m.face_number()) == (r["vertices"], r["faces"])
    # The CLI's repairs (the same order) give the same mesh.
    cli("convert", path, "--weld", "--split-non-manifold", "--fill-holes", 64, "--orient", "-o", tmp_path / "ref.off")
    ref_set = load(tmp_path / "ref.off")
    ref = ref_set.current_mesh()
    assert np.array_equal(m.face_matrix(), ref.face_matrix())
    assert np.allclose(m.vertex_matrix(), ref.vertex_matrix(), rtol=0, atol=1e-6)
    # Now the skeleton runs: one tree (genus 0).
    sk = ms.apply_filter("msp_curve_skeleton")
    assert sk["nodes"] > 100 and sk["edges"] == sk["nodes"] - 1, sk
    # A second repair has nothing to do and leaves the mesh as it is.
    ms.set_current_mesh(0)
    again = ms.apply_filter("meshing_repair_for_slicekit")
    assert again["changed"] == 0 and again["faces"] == r["faces"], again


def test_repair_keeps_colours_selection_and_quality(plugin):
    ms = load(TRICERATOPS)
    v, f = ms.current_mesh().vertex_matrix(), ms.current_mesh().face_matrix()
    # A clean closed mesh: nothing changes, not even the arrays' order.
    r = ms.apply_filter("meshing_repair_for_slicekit")
    assert r["changed"] == 0 and (r["faces_flipped"], r["vertices_split"], r["holes_filled"]) == (0, 0, 0), r
    assert np.array_equal(ms.current_mesh().face_matrix(), f)
    # Ten flipped faces with their own colours: turned back, colours kept face by face.
    rng = np.random.default_rng(7)
    fcol = rng.uniform(0, 1, (len(f), 4))
    fcol[:, 3] = 1
    vcol = rng.uniform(0, 1, (len(v), 4))
    vcol[:, 3] = 1
    flipped = f.copy()
    flipped[:10] = flipped[:10, ::-1]
    ms2 = pymeshlab.MeshSet()
    ms2.add_mesh(pymeshlab.Mesh(v, flipped, v_color_matrix=vcol, f_color_matrix=fcol))
    r = ms2.apply_filter("meshing_repair_for_slicekit")
    m = ms2.current_mesh()
    assert r["changed"] == 1 and r["faces_flipped"] == 10, r
    # The ten faces come back as the original's (each a rotation of the clean face).
    got = m.face_matrix()
    for t in range(len(f)):
        assert tuple(got[t]) in {tuple(np.roll(f[t], k)) for k in range(3)}, t
    assert np.allclose(m.face_color_matrix(), fcol, atol=1 / 255)
    assert np.allclose(m.vertex_color_matrix(), vcol, atol=1 / 255)
    # A hole where vertex 0 and its neighbours were (their faces removed): closed by a refined
    # patch; the input's vertices keep their quality, selection and order (the unreferenced ones
    # are left out), the patch's new vertices get quality 0 and lie within the hole's rim.
    ring = np.unique(f[(f == 0).any(1)])
    gone = np.isin(f, ring).any(1)
    keep = np.flatnonzero(~gone)
    used = np.unique(f[keep])
    rim = np.setdiff1d(np.unique(f[gone]), ring)
    ms3 = pymeshlab.MeshSet()
    q = np.arange(len(v), dtype=float) + 1
    ms3.add_mesh(pymeshlab.Mesh(v, f[keep], v_scalar_array=q))
    ms3.apply_filter("compute_selection_by_condition_per_vertex", condselect="x > 0")
    sel = ms3.current_mesh().vertex_selection_array().copy()
    r = ms3.apply_filter("meshing_repair_for_slicekit")
    m = ms3.current_mesh()
    assert r["holes_filled"] == 1 and r["boundary_edges"] == 0 and r["boundary_edges_before"] == len(rim), r
    assert r["genus"] == 0 and 0 < r["hole_patch_area_fraction"] < 0.01, r
    added = m.vertex_number() - len(used)
    assert added > 0 and m.face_number() > len(keep), (added, m.face_number())
    assert np.array_equal(m.vertex_scalar_array()[: len(used)], q[used])
    assert (m.vertex_scalar_array()[len(used) :] == 0).all()
    assert np.array_equal(m.vertex_selection_array()[: len(used)], sel[used])
    lo, hi = v[rim].min(0), v[rim].max(0)
    inner = m.vertex_matrix()[len(used) :]
    assert ((inner > lo - 1e-6) & (inner < hi + 1e-6)).all()
    # Off switches reach the core: nothing is filled with FillHoles = 0.
    ms4 = pymeshlab.MeshSet()
    ms4.add_mesh(pymeshlab.Mesh(v, f[keep]))
    r = ms4.apply_filter("meshing_repair_for_slicekit", fillholes=0)
    assert r["changed"] == 0 and r["boundary_edges"] == len(rim), r
    # Faces the core refuses — one using a vertex twice, a repeat of face 5 — are dropped; the
    # rest is the triceratops again, face for face.
    ms5 = pymeshlab.MeshSet()
    ms5.add_mesh(pymeshlab.Mesh(v, np.vstack([f[:7], [[0, 0, 1]], f[5:6, ::-1], f[7:]])))
    r = ms5.apply_filter("meshing_repair_for_slicekit")
    assert (r["faces_with_a_repeated_vertex_dropped"], r["repeated_faces_dropped"], r["changed"]) == (1, 1, 1), r
    assert np.array_equal(ms5.current_mesh().face_matrix(), f)
    assert ms5.apply_filter("compute_minimum_slice_perimeter")["vertices"] == len(v)
    # A Möbius band cannot be oriented: reported, not an error, and the band is left as it is.
    n = 24
    ang = 2 * np.pi * np.arange(n) / n
    mv = []
    for a in ang:
        for s in (-0.3, 0.3):
            w = s * np.cos(a / 2)
            mv.append([(1 + w) * np.cos(a), (1 + w) * np.sin(a), s * np.sin(a / 2)])
    mf = []
    for i in range(n):
        a0, b0 = 2 * i, 2 * i + 1
        a1, b1 = (2 * i + 2, 2 * i + 3) if i + 1 < n else (1, 0)  # the half twist
        mf += [[a0, a1, b1], [a0, b1, b0]]
    ms6 = pymeshlab.MeshSet()
    ms6.add_mesh(pymeshlab.Mesh(np.array(mv), np.array(mf)))
    r = ms6.apply_filter("meshing_repair_for_slicekit", fillholes=0)
    assert (r["one_sided"], r["oriented"], r["changed"]) == (1, 0, 0), r
    assert ms6.current_mesh().face_number() == 2 * n
    # The triceratops as a triangle soup (every face its own corners, as some exporters write
    # it) welds back: its vertices, faces and MSP. Weld off, it stays a soup.
    soup = pymeshlab.Mesh(v[f].reshape(-1, 3), np.arange(3 * len(f)).reshape(-1, 3))
    ms7 = pymeshlab.MeshSet()
    ms7.add_mesh(soup)
    # Weld off, filling every triangle's "hole" would double the surface: left open.
    r = ms7.apply_filter("meshing_repair_for_slicekit", weld=False)
    assert r["boundary_edges"] == 3 * len(f) and r["vertices_welded"] == 0 and r["holes_filled"] == 0, r
    assert r["hole_patch_area_fraction"] > 0.25, r
    r = ms7.apply_filter("meshing_repair_for_slicekit")
    m = ms7.current_mesh()
    assert r["vertices_welded"] == 3 * len(f) - len(v), r
    assert (m.vertex_number(), m.face_number(), r["boundary_edges"], r["genus"]) == (len(v), len(f), 0, 0), r
    assert np.array_equal(m.vertex_matrix()[m.face_matrix()], v[f])
    q = ms7.apply_filter("compute_minimum_slice_perimeter")
    ref = load(TRICERATOPS)
    q0 = ref.apply_filter("compute_minimum_slice_perimeter")
    assert q["median"] == q0["median"] and q["max"] == q0["max"]
    KEEP.extend([ms2, ms3, ms4, ms5, ms6, ms7, ref])


# ---- MeshLab 2020.09 (Debian 12): one .mlx through meshlabserver under Xvfb ----

MLX = """<!DOCTYPE FilterScript>
<FilterScript>
 <filter name="Compute Minimum Slice Perimeter (MSP)">
  <Param type="RichInt" name="Slices" value="8"/>
  <Param type="RichBool" name="Refine" value="false"/>
  <Param type="RichEnum" name="RefineSearch" value="0" enum_val0="Backtrack" enum_val1="Scan" enum_cardinality="2"/>
 </filter>
 <filter name="MSP Hierarchical Segmentation">
  <Param type="RichInt" name="Levels" value="3"/>
  <Param type="RichInt" name="Level" value="0"/>
  <Param type="RichInt" name="MaxParts" value="0"/>
  <Param type="RichBool" name="BodyAndLimbs" value="true"/>
  <Param type="RichFloat" name="CoarseStep" value="0.25"/>
  <Param type="RichFloat" name="CoarseAreaFraction" value="0.35"/>
  <Param type="RichBool" name="SliceClosing" value="true"/>
  <Param type="RichFloat" name="AreaFraction" value="0.25"/>
  <Param type="RichBool" name="RefinedMsp" value="false"/>
 </filter>
 <filter name="MSP Curve Skeleton">
  <Param type="RichFloat" name="Salience" value="2000"/>
  <Param type="RichInt" name="Tips" value="0"/>
  <Param type="RichBool" name="Parts" value="false"/>
  <Param type="RichBool" name="Smoothing" value="false"/>
  <Param type="RichBool" name="Retrace" value="false"/>
  <Param type="RichFloat" name="ChordRatio" value="1"/>
  <Param type="RichFloat" name="NodeFraction" value="0.25"/>
  <Param type="RichFloat" name="MergeJunctions" value="0.2"/>
 </filter>
</FilterScript>
"""

MLX_REPAIR = """<!DOCTYPE FilterScript>
<FilterScript>
 <filter name="Repair for SliceKit (weld seams, split non-manifold, fill holes, orient)">
  <Param type="RichBool" name="Weld" value="true"/>
  <Param type="RichFloat" name="WeldDistance" value="0"/>
  <Param type="RichBool" name="SplitNonManifold" value="true"/>
  <Param type="RichInt" name="FillHoles" value="64"/>
  <Param type="RichBool" name="Orient" value="true"/>
 </filter>
"""


def read_binary_ply(path):
    """(vertex records, face records) of a binary little-endian PLY as dicts of arrays."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    assert "format binary_little_endian 1.0" in header
    types = {"float": "f4", "double": "f8", "uchar": "u1", "int": "i4", "uint": "u4", "char": "i1"}
    elements, cur = [], None
    for line in header:
        w = line.split()
        if w[0] == "element":
            cur = [w[1], int(w[2]), []]
            elements.append(cur)
        elif w[0] == "property":
            cur[2].append(("list", w[2], w[3], w[4]) if w[1] == "list" else (w[2], types[w[1]]))
    off, out = end, {}
    for name, count, props in elements:
        if all(len(p) == 2 for p in props):
            dt = np.dtype([(p[0], "<" + p[1]) for p in props])
            out[name] = np.frombuffer(data, dt, count, off)
            off += dt.itemsize * count
        else:  # faces: uchar count + int indices, then scalar properties
            recs = []
            for _ in range(count):
                rec = {}
                for p in props:
                    if p[0] == "list":
                        (n,) = struct.unpack_from("<B", data, off)
                        off += 1
                        rec[p[3]] = struct.unpack_from(f"<{n}i", data, off)
                        off += 4 * n
                    else:
                        dt = np.dtype("<" + p[1])
                        rec[p[0]] = np.frombuffer(data, dt, 1, off)[0]
                        off += dt.itemsize
                recs.append(rec)
            out[name] = recs
    return out


@pytest.mark.skipif(shutil.which("xvfb-run") is None or not Path("/usr/bin/meshlabserver").exists(), reason="needs meshlab and xvfb")
def test_meshlabserver_2020_runs_an_mlx_script(tmp_path):
    if not HUMAN.exists():
        pytest.skip(f"SKIP: {HUMAN} missing")
    build("2020.09")
    prefix = tmp_path / "prefix"
    out = subprocess.run(
        ["bash", str(ROOT / "meshlab_plugin" / "install_2020.sh"), "--prefix", str(prefix)], capture_output=True, text=True, check=False
    )
    assert out.returncode == 0, out.stderr
    server = prefix / "bin" / "meshlabserver"
    (tmp_path / "s.mlx").write_text(MLX)
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    run = subprocess.run(
        ["xvfb-run", "-a", str(server), "-i", str(HUMAN), "-o", str(tmp_path / "out.ply"), "-m", "vq", "fq", "fc", "-s", str(tmp_path / "s.mlx")],
        capture_output=True, text=True, check=False, env=env, timeout=600,
    )
    log = run.stdout + run.stderr
    assert run.returncode == 0, log
    assert "MSP Curve Skeleton: nodes=" in log and "MSP Hierarchical Segmentation: parts=" in log
    # MSP alone: vertex quality against the CLI (2020.09 stores float coordinates and quality).
    (tmp_path / "msp.mlx").write_text(MLX[: MLX.index(" <filter name=\"MSP Hierarchical")] + "</FilterScript>\n")
    msp_run = subprocess.run(
        ["xvfb-run", "-a", str(server), "-i", str(HUMAN), "-o", str(tmp_path / "msp.ply"), "-m", "vq", "-s", str(tmp_path / "msp.mlx")],
        capture_output=True, text=True, check=False, env=env, timeout=600,
    )
    assert msp_run.returncode == 0, msp_run.stdout + msp_run.stderr
    cli("msp", HUMAN, "-o", tmp_path / "msp.csv")
    ref_msp = read_csv(tmp_path / "msp.csv")["msp"]
    got = read_binary_ply(tmp_path / "msp.ply")["vertex"]["quality"].astype(float)
    rel = np.abs(got - ref_msp) / ref_msp
    assert np.median(rel) <= 1e-6 and np.quantile(rel, 0.99) <= 1e-4, (np.median(rel), rel.max())
    # On the same input — the float coordinates MeshLab 2020.09 holds, as it saved them — the
    # MSP equals the CLI's to 1e-6 relative (quality is stored as float: ~6e-8).
    cli("msp", tmp_path / "msp.ply", "-o", tmp_path / "msp_same.csv")
    same = read_csv(tmp_path / "msp_same.csv")["msp"]
    rel_same = np.abs(got - same) / same
    assert rel_same.max() <= 1e-6, rel_same.max()
    ply = read_binary_ply(tmp_path / "out.ply")
    # The skeleton filter's node id went into vertex quality last; MSP and labels are compared
    # through the log and the face quality (2020.09 is float: MSP to float precision).
    cli("segment", HUMAN, "--levels", 3, "-o", tmp_path / "ref.seg")
    ref = np.loadtxt(tmp_path / "ref.seg", dtype=int)
    fq = np.array([r["quality"] for r in ply["face"]])
    agree = np.mean(fq.astype(int) == ref)
    print(f"2020.09 labels equal to the CLI's on {agree:.4f} of the faces; MSP relative error median {np.median(rel):.2e}, "
          f"max {rel.max():.2e} (double input), max {rel_same.max():.2e} (the same float input)")
    assert agree >= 0.95, agree  # float input coordinates can move a few boundary faces
    cli("skeleton", HUMAN, "-o", tmp_path / "sk.json")
    nodes = len(json.loads((tmp_path / "sk.json").read_text())["nodes"])
    vq = ply["vertex"]["quality"]
    assert vq.min() >= 0 and vq.max() < nodes * 1.2
    # An error is logged and reported by the exit code, and meshlabserver exits cleanly.
    (tmp_path / "open.off").write_text(
        "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n"
    )
    bad = subprocess.run(
        ["xvfb-run", "-a", str(server), "-i", str(tmp_path / "open.off"), "-o", str(tmp_path / "bad.ply"), "-s", str(tmp_path / "s.mlx")],
        capture_output=True, text=True, check=False, env=env, timeout=120,
    )
    blog = bad.stdout + bad.stderr
    assert bad.returncode == 255 and "failed: " in blog and "manifold" in blog, blog
    # The repair filter first: the non-manifold dino is split and skeletonised in one script.
    dino = gunzipped("models/dino_48k_vhacd.off.gz", tmp_path)
    skeleton = MLX[MLX.index(' <filter name="MSP Curve Skeleton">') :]
    (tmp_path / "repair.mlx").write_text(MLX_REPAIR + skeleton)
    fixed = subprocess.run(
        ["xvfb-run", "-a", str(server), "-i", str(dino), "-o", str(tmp_path / "dino.ply"), "-s", str(tmp_path / "repair.mlx")],
        capture_output=True, text=True, check=False, env=env, timeout=600,
    )
    flog = fixed.stdout + fixed.stderr
    assert fixed.returncode == 0, flog
    assert "vertices_split=2," in flog and "MSP Curve Skeleton: nodes=" in flog, flog
