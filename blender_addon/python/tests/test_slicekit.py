"""pytest for the bpy-free slicekit package (needs target/release/libslicekit.so)."""

import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import slicekit

ROOT = Path(__file__).resolve().parents[3]
TRICERATOPS = ROOT / "rust-core" / "assets" / "triceratops.off"
CLI = ROOT / "target" / "release" / "slicekit"


def torus(nu=60, nv=30, big=3.0, small=1.0):
    u = np.linspace(0, 2 * np.pi, nu, endpoint=False)[:, None]
    v = np.linspace(0, 2 * np.pi, nv, endpoint=False)[None, :]
    r = big + small * np.cos(v) + 0 * u
    pts = np.stack([r * np.cos(u), r * np.sin(u), np.broadcast_to(small * np.sin(v), r.shape)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a, b = i * nv + j, ((i + 1) % nu) * nv + j
    c, d = ((i + 1) % nu) * nv + (j + 1) % nv, i * nv + (j + 1) % nv
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return pts, faces


def test_version_and_library():
    assert slicekit.abi_version() == 7
    assert slicekit.version()
    assert Path(slicekit.library_path()).is_file()
    if os.environ.get("SLICEKIT_EXPECT_WHEEL"):  # run against the installed wheel
        assert "site-packages" in slicekit.__file__ and "site-packages" in slicekit.library_path()


def test_torus_msp_is_tube_circumference():
    v, f = torus(120, 40)
    m = slicekit.Mesh(v, f)
    assert (m.n_vertices, m.n_faces) == (4800, 9600)
    assert m.topology()["genus"] == 1
    r = slicekit.msp(m)
    assert r["msp"].shape == (4800,) and r["normals"].shape == (4800, 3)
    assert np.all(np.abs(r["msp"] - 2 * math.pi) / (2 * math.pi) < 0.02)
    assert not r["open"].any()
    pts, is_open = slicekit.slice_polyline(m, 0, r["normals"][0])
    assert not is_open and np.allclose(pts[0], pts[-1])
    assert abs(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum() - r["msp"][0]) < 1e-9


def test_equals_the_cli(tmp_path):
    if not CLI.exists():
        pytest.skip("target/release/slicekit not built")
    csv = tmp_path / "msp.csv"
    subprocess.run([str(CLI), "msp", str(TRICERATOPS), "-o", str(csv)], check=True)
    cli = np.loadtxt(csv, delimiter=",", skiprows=1)
    r = slicekit.msp(slicekit.Mesh.load(TRICERATOPS))
    assert np.array_equal(cli[:, 1], r["msp"])
    assert np.array_equal(cli[:, 2], r["deviation"])
    assert np.array_equal(cli[:, 3:6], r["normals"])


def test_refined_arc_searches_equal_the_cli(tmp_path):
    if not CLI.exists():
        pytest.skip("target/release/slicekit not built")
    m = slicekit.Mesh.load(TRICERATOPS)
    plain = slicekit.msp(m)["msp"]
    for search in ("backtrack", "scan"):
        csv = tmp_path / f"{search}.csv"
        subprocess.run(
            [str(CLI), "msp", str(TRICERATOPS), "--refine", "--refine-search", search, "-o", str(csv)], check=True
        )
        cli = np.loadtxt(csv, delimiter=",", skiprows=1)
        r = slicekit.msp(m, refine=True, refine_search=search)
        assert np.array_equal(cli[:, 1], r["msp"]) and np.array_equal(cli[:, 2], r["deviation"])
        assert not np.array_equal(r["msp"], plain)
    with pytest.raises(ValueError, match="refine_search"):
        slicekit.msp(m, refine=True, refine_search="golden")


def test_bad_input_raises_with_the_library_message():
    v, f = torus(10, 8)
    with pytest.raises(slicekit.SliceKitError, match="empty"):
        slicekit.Mesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=int))
    bad = v.copy()
    bad[3, 1] = np.nan
    with pytest.raises(slicekit.SliceKitError, match="vertex 3 has a non-finite"):
        slicekit.Mesh(bad, f)
    with pytest.raises(slicekit.SliceKitError, match="references vertex 999"):
        slicekit.Mesh(v, np.vstack([f, [[0, 1, 999]]]))
    with pytest.raises(slicekit.SliceKitError, match="outside"):
        slicekit.Mesh(v, np.vstack([f, [[0, 1, -1]]]))
    with pytest.raises(slicekit.SliceKitError) as e:
        slicekit.msp(slicekit.Mesh(v, f), slices=0)
    assert e.value.code == 2
    with pytest.raises(slicekit.SliceKitError, match="No such file"):
        slicekit.Mesh.load("/nonexistent.off")
    # Integers the C fields cannot hold are refused here, not wrapped (2**32 would be vertex 0).
    m = slicekit.Mesh(v, f)
    with pytest.raises(ValueError, match="vertex"):
        slicekit.slice_polyline(m, 2**32, (0, 0, 1))
    with pytest.raises(ValueError, match="slices"):
        slicekit.msp(m, slices=-1)
    with pytest.raises(ValueError, match="levels"):
        slicekit.segment(m, levels=2**32 + 3)
    # Nor is a fraction cut to an integer: not a parameter, not a vertex id.
    for bad in (2.5, "8", None):
        with pytest.raises(ValueError, match="slices must be an integer"):
            slicekit.msp(m, slices=bad)
    with pytest.raises(ValueError, match="vertex"):
        slicekit.slice_polyline(m, 1.5, (0, 0, 1))
    for bad in (f + 0.5, np.where(f == 3, np.nan, f), f.astype(str)):
        with pytest.raises(slicekit.SliceKitError, match="not an integer"):
            slicekit.Mesh(v, bad)
    # Integral floats and numpy integers are integers.
    assert slicekit.Mesh(v, f.astype(float)).n_faces == len(f)
    assert np.array_equal(slicekit.msp(m, slices=8.0)["msp"], slicekit.msp(m, slices=np.int64(8))["msp"])
    # A normal is only a direction, however long or short.
    n = slicekit.msp(m)["normals"][0]
    for s in (1e300, 1e-300):
        assert np.allclose(slicekit.slice_polyline(m, 0, n * s)[0], slicekit.slice_polyline(m, 0, n)[0])


def test_progress_and_cancel():
    m = slicekit.Mesh(*torus(200, 100))
    seen = []
    slicekit.msp(m, progress=lambda x: seen.append(x) or True)
    assert seen and seen[-1] == 1.0 and seen == sorted(seen)
    with pytest.raises(slicekit.SliceKitError) as e:
        slicekit.msp(m, progress=lambda x: x < 0.2)
    assert e.value.code == 5

    def boom(_x):
        raise KeyError("from the callback")

    with pytest.raises(KeyError):
        slicekit.msp(m, progress=boom)


def test_sdf_of_a_sphere_like_torus_tube():
    m = slicekit.Mesh(*torus(120, 40))
    s = slicekit.sdf(m)
    assert np.isfinite(s).mean() > 0.95
    assert 1.5 < np.nanmedian(s) < 2.3  # the tube diameter is 2


def test_segment_equals_the_cli(tmp_path):
    if not CLI.exists():
        pytest.skip("target/release/slicekit not built")
    seg = tmp_path / "s.seg"
    subprocess.run([str(CLI), "segment", str(TRICERATOPS), "-o", str(seg)], check=True)
    r = slicekit.segment(slicekit.Mesh.load(TRICERATOPS))
    assert len(r["levels"]) == 3
    assert np.array_equal(np.loadtxt(seg, dtype=np.int64), r["levels"][-1].astype(np.int64))
    # nesting: every finer part inside one coarser part
    for a, b in zip(r["levels"], r["levels"][1:]):
        for label in np.unique(b):
            assert len(np.unique(a[b == label])) == 1
    assert all(n["level"] >= 1 for n in r["tree"])


def test_segment_options_reach_the_core(tmp_path):
    if not CLI.exists():
        pytest.skip("target/release/slicekit not built")
    m = slicekit.Mesh.load(TRICERATOPS)
    opts = dict(core_and_limbs=False, coarse_step=0.3, slice_closing=False, min_thickness_step=0)
    subprocess.run(
        [str(CLI), "segment", str(TRICERATOPS), "--no-limbs", "--coarse-step", "0.3", "--no-slice-closing",
         "--min-thickness-step", "0", "--all-levels", str(tmp_path)],
        check=True,
    )
    r, d = slicekit.segment(m, **opts), slicekit.segment(m, coarse_step=None)
    for level, (a, b) in enumerate(zip(r["levels"], d["levels"])):
        cli = np.loadtxt(tmp_path / f"level{level + 1}.seg", dtype=np.int64)
        assert np.array_equal(cli, a.astype(np.int64))
        assert not np.array_equal(a, b)  # these switches change every level of this mesh
    with pytest.raises(TypeError, match="coarse_stpe"):
        slicekit.segment(m, coarse_stpe=0.3)
    with pytest.raises(slicekit.SliceKitError, match="coarse_step"):
        slicekit.segment(m, coarse_step=1.5)


def test_skeleton_of_a_torus_has_one_cycle_and_maps_every_vertex():
    v, f = torus(48, 16)
    m = slicekit.Mesh(v, f)
    s = slicekit.skeleton(m, salience=0)
    k = len(s["radius"])
    assert k == m.n_vertices  # no branch removal: every vertex survives
    assert len(s["edges"]) - k + 1 == 1  # cycle rank = genus
    assert s["vertex_to_node"].max() < k
    d = slicekit.skeleton(slicekit.Mesh.load(TRICERATOPS))
    assert len(d["edges"]) == len(d["radius"]) - 1 and d["branches"]
    # node_branch: -1 exactly at the junctions, elsewhere the branch holding the node.
    degree = np.bincount(d["edges"].ravel(), minlength=len(d["radius"]))
    nb = d["node_branch"]
    assert np.array_equal(nb == -1, degree >= 3)
    assert all(int(x) in d["branches"][nb[x]] for x in np.nonzero(nb >= 0)[0])
    assert set(nb[d["vertex_to_node"]].tolist()) - {-1} == set(range(len(d["branches"])))
    # Retraced: the same tree and branches, shorter (the chords replaced).
    r = slicekit.skeleton(slicekit.Mesh.load(TRICERATOPS), retrace=True)
    assert len(r["edges"]) == len(r["radius"]) - 1 and len(r["branches"]) == len(d["branches"])

    def total(s):
        p = s["positions"]
        e = s["edges"].astype(np.int64)
        return float(np.linalg.norm(p[e[:, 0]] - p[e[:, 1]], axis=1).sum())

    assert total(r) < total(d)
    # Without chord deferral (the thesis's swap order): another skeleton, with chords.
    c = slicekit.skeleton(slicekit.Mesh.load(TRICERATOPS), chord=0)
    assert len(c["edges"]) == len(c["radius"]) - 1 and len(c["radius"]) != len(d["radius"])

    def longest(s):
        p, e = s["positions"], s["edges"].astype(np.int64)
        return float(np.linalg.norm(p[e[:, 0]] - p[e[:, 1]], axis=1).max())

    assert longest(c) > longest(d)
    with pytest.raises(slicekit.SliceKitError, match="chord"):
        slicekit.skeleton(slicekit.Mesh.load(TRICERATOPS), chord=-1)
    # Dense nodes: more of the candidates back, more nodes, the same branches.
    n = slicekit.skeleton(slicekit.Mesh.load(TRICERATOPS), node_fraction=1.0)
    assert len(n["radius"]) > len(d["radius"]) and len(n["branches"]) == len(d["branches"])
    with pytest.raises(slicekit.SliceKitError, match="node fraction"):
        slicekit.skeleton(slicekit.Mesh.load(TRICERATOPS), node_fraction=0)
    # Junction merging: never more branches than without it, the same tips.
    u = slicekit.skeleton(slicekit.Mesh.load(TRICERATOPS), merge_junctions=0)
    tips = lambda s: int((np.bincount(s["edges"].ravel().astype(np.int64), minlength=len(s["radius"])) == 1).sum())
    assert len(d["branches"]) <= len(u["branches"]) and tips(d) == tips(u)
    with pytest.raises(slicekit.SliceKitError, match="junction merge"):
        slicekit.skeleton(slicekit.Mesh.load(TRICERATOPS), merge_junctions=-1)
    # A tip count instead of the threshold: exactly that many tips, more with a higher count.
    few, more = (slicekit.skeleton(slicekit.Mesh.load(TRICERATOPS), tips=k) for k in (3, 5))
    assert (tips(few), tips(more)) == (3, 5) and len(few["branches"]) < len(more["branches"])
    with pytest.raises(ValueError, match="tips"):
        slicekit.skeleton(slicekit.Mesh.load(TRICERATOPS), tips=-1)
    # One branch per limb: four legs, head and tail (the segmentation's 7 level-1 parts).
    by_parts = slicekit.skeleton(slicekit.Mesh.load(TRICERATOPS), parts=True)
    assert tips(by_parts) == 6 and slicekit.segment(slicekit.Mesh.load(TRICERATOPS))["levels"][0].max() == 6


def test_progressive_mesh_extract_weight_refine_and_cache(tmp_path):
    m = slicekit.Mesh.load(TRICERATOPS)
    pm = slicekit.ProgressiveMesh(m)
    assert pm.collapses > m.n_vertices // 2
    small = pm.extract(1000)
    assert small["faces"].shape == (1000, 3) and small["orig_id"].max() < m.n_vertices
    region = np.arange(300)
    plain = np.isin(small["orig_id"], region).sum()
    heavy = pm.extract(1000, scheme="uniform", region=region, omega=3)
    got = np.isin(heavy["orig_id"], region).sum()
    assert heavy["faces"].shape == (1000, 3)
    assert abs(got - min(300, round(3 * plain))) <= 1
    assert pm.refine(1000, region[:20], 10)["faces"].shape == (1000, 3)
    path = tmp_path / "seq.skpm"
    pm.save(path)
    again = slicekit.ProgressiveMesh.load(path, m)
    assert again.collapses == pm.collapses
    with pytest.raises(slicekit.SliceKitError, match="weight"):
        pm.extract(1000, scheme="nonuniform", weights=np.full(m.n_vertices, np.nan))
    with pytest.raises(ValueError):
        pm.extract(1000, scheme="bogus")
    with pytest.raises(ValueError, match="faces"):
        pm.extract(-1)
    with pytest.raises(ValueError, match="region"):
        pm.extract(1000, scheme="uniform", region=np.array([-1, 2]), omega=2)
    with pytest.raises(ValueError, match="selected"):
        pm.refine(1000, [0.5])


def test_progressive_mesh_turns_flipped_faces(tmp_path):
    pts, faces = torus()
    bad = faces.copy()
    bad[[3, 50, 700]] = bad[[3, 50, 700]][:, [0, 2, 1]]
    m = slicekit.Mesh(pts, bad)
    pm = slicekit.ProgressiveMesh(m)

    def canon(tris):
        r = np.argmin(tris, axis=1)[:, None]
        return np.take_along_axis(tris, (r + np.arange(3)) % 3, axis=1)

    # Zero collapses: the input with its three flipped faces turned back.
    full = pm.extract(len(faces))
    assert np.array_equal(canon(full["orig_id"][full["faces"]]), canon(faces))
    small = pm.extract(400)["faces"]
    directed = np.concatenate([small[:, [0, 1]], small[:, [1, 2]], small[:, [2, 0]]])
    assert len(np.unique(directed, axis=0)) == len(directed)
    path = tmp_path / "flipped.skpm"
    pm.save(path)
    again = slicekit.ProgressiveMesh.load(path, m)
    w = again.extract(400, scheme="uniform", region=np.arange(200), omega=2)
    assert w["faces"].shape == (400, 3)


def test_oriented_turns_flipped_faces_and_refuses_a_moebius_band():
    pts, faces = torus()
    bad = faces.copy()
    bad[[3, 50, 700]] = bad[[3, 50, 700]][:, [0, 2, 1]]
    m = slicekit.Mesh(pts, bad)
    assert m.topology()["inconsistent_edges"] > 0
    assert np.array_equal(m.faces, bad) and np.array_equal(m.vertices, pts)
    o, turned = m.oriented()
    assert turned == 3 and o.topology()["inconsistent_edges"] == 0
    assert np.array_equal(o.faces, faces) and np.array_equal(o.vertices, pts)
    # Inside out as a whole: kept by majority, turned with outward=True.
    inv = slicekit.Mesh(pts, faces[:, [0, 2, 1]])
    assert inv.oriented()[1] == 0
    out, turned = inv.oriented(outward=True)
    assert turned == len(faces) and np.array_equal(out.faces, faces)
    # A band of 8 quads joined with a half twist.
    a = np.arange(8) * 2 * np.pi / 8
    tw, tz = 0.3 * np.cos(a / 2), 0.3 * np.sin(a / 2)
    band = np.concatenate(
        [np.stack([np.cos(a) * (2 + tw), np.sin(a) * (2 + tw), tz], -1), np.stack([np.cos(a) * (2 - tw), np.sin(a) * (2 - tw), -tz], -1)],
        axis=1,
    ).reshape(-1, 3)
    tris = []
    for i in range(8):
        p, q = 2 * i, 2 * i + 1
        r, s = (2 * i + 2, 2 * i + 3) if i < 7 else (1, 0)
        tris += [[p, q, s], [p, s, r]]
    with pytest.raises(slicekit.SliceKitError, match="orient"):
        slicekit.Mesh(band, np.array(tris)).oriented()


def test_split_non_manifold_gives_a_bow_tie_its_own_vertices():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 0, 0], [0, -1, 0], [0, 0, -1]], float)
    t = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3], [0, 4, 5], [0, 6, 4], [0, 5, 6], [4, 6, 5]])
    m = slicekit.Mesh(v, t)
    assert m.topology()["non_manifold_vertices"] == 1 and m.topology()["non_manifold_edges"] == 0
    with pytest.raises(slicekit.SliceKitError, match="manifold"):
        slicekit.msp(m)
    s, src = m.split_non_manifold()
    assert s.topology()["non_manifold_vertices"] == 0
    assert s.n_vertices == 8 and list(src) == [0] and s.topology()["components"] == 2
    assert np.array_equal(s.vertices[:7], v) and np.array_equal(s.vertices[7], v[0])
    assert len(slicekit.msp(s)["msp"]) == 8
    same, none = slicekit.Mesh(*torus()).split_non_manifold()
    assert none.size == 0 and same.n_vertices == 1800


def test_a_torus_soup_welds_back_with_the_same_msp():
    v, t = torus()
    soup = slicekit.Mesh(v[t].reshape(-1, 3), np.arange(3 * len(t)).reshape(-1, 3))
    assert soup.topology()["boundary_edges"] == 3 * len(t)
    w, to = soup.welded()
    assert w.n_vertices == len(v) and w.topology()["genus"] == 1 and w.topology()["boundary_edges"] == 0
    # Corner k of the soup is vertex t.ravel()[k] of the torus, at the same place.
    assert np.array_equal(w.vertices[to], v[t.ravel()])
    msp_w = slicekit.msp(w)["msp"][to]
    assert np.array_equal(msp_w, slicekit.msp(slicekit.Mesh(v, t))["msp"][t.ravel()])
    with pytest.raises(slicekit.SliceKitError, match="finite"):
        soup.welded(-1)
    # Every corner within the tolerance of every other: no edge has two ends to zip.
    assert soup.welded(1e9)[0].n_vertices == soup.n_vertices


def test_repair_takes_a_split_soup_with_a_hole_to_a_closed_torus():
    v, t = torus()
    # The torus as a soup, minus the faces around vertex 0, with a flipped face.
    keep = ~(t == 0).any(1)
    tt = t[keep].copy()
    tt[5] = tt[5, ::-1]
    soup = slicekit.Mesh(v[tt].reshape(-1, 3), np.arange(3 * len(tt)).reshape(-1, 3))
    m, rep = slicekit.repair(soup)
    assert (rep["boundary_edges"], rep["non_manifold_edges"], rep["genus"]) == (0, 0, 1), rep
    assert rep["welded"] == 3 * len(tt) - (len(v) - 1) and rep["holes_filled"] == 1 and rep["faces_flipped"] == 1
    src = rep["source"]
    # The 6-edge hole's refined patch: triangles between the loop's vertices, none inside.
    assert len(src) == m.n_vertices == len(v) - 1 and (src == -1).sum() == 0
    fan, rep_fan = slicekit.repair(soup, patch="fan")
    assert fan.n_vertices == len(v) and (rep_fan["source"] == -1).sum() == 1  # the fan's centre
    assert rep_fan["genus"] == 1 and rep_fan["boundary_edges"] == 0
    # Every other vertex stands for a soup corner at its place.
    assert np.array_equal(m.vertices[src >= 0], soup.vertices[src[src >= 0]])
    assert np.array_equal(m.vertices[rep["vertex_of"]], soup.vertices)
    assert len(slicekit.skeleton(m)["edges"]) > 0
    # Nothing to do: the same mesh back.
    same, rep = slicekit.repair(slicekit.Mesh(v, t))
    assert same.n_vertices == len(v) and rep["faces_flipped"] == rep["welded"] == rep["holes_filled"] == 0
    # A soup's every triangle is not a hole to fill.
    _, rep = slicekit.repair(soup, weld=None)
    assert rep["holes_filled"] == 0 and rep["patch_fraction"] > slicekit._api.MAX_PATCH_FRACTION


def test_fill_holes_closes_a_torus_with_a_hole():
    pts, faces = torus()
    keep = np.ones(len(faces), bool)
    keep[[0, len(faces) // 2]] = False  # the two triangles of one quad: a 4-edge hole
    m = slicekit.Mesh(pts, faces[keep])
    assert m.topology()["boundary_edges"] == 4
    f, holes = m.fill_holes(4)
    assert holes == 1 and f.topology()["boundary_edges"] == 0 and f.topology()["genus"] == 1
    assert f.n_vertices == m.n_vertices + 1 and np.array_equal(f.faces[: m.n_faces], m.faces)
    assert (f.face_origin()[m.n_faces :] == 2**32 - 1).all()
    assert m.fill_holes(3)[1] == 0
    with pytest.raises(ValueError):
        m.fill_holes(-1)


def test_filled_patches_a_big_hole_and_refuses_a_grid():
    pts, faces = torus(48, 24)
    # The faces around the 3 x 3 vertices at the outer equator near angle 0: a 14-edge hole.
    near = np.zeros(len(pts), bool)
    for i in (47, 0, 1):
        for j in (23, 0, 1):
            near[i * 24 + j] = True
    m = slicekit.Mesh(pts, faces[~near[faces].any(1)])
    used = np.unique(m.faces)
    m = slicekit.Mesh(m.vertices[used], np.searchsorted(used, m.faces))
    assert m.topology()["boundary_edges"] == 14  # the block's corners cut by the diagonals
    f, rep = m.filled()
    assert rep["holes"] == 1 and not rep["too_large"] and 0 < rep["patch_area_fraction"] < 0.02, rep
    assert rep["vertices_added"] > 0 and f.n_vertices == m.n_vertices + rep["vertices_added"]
    assert f.topology()["boundary_edges"] == 0 and f.topology()["genus"] == 1
    assert np.array_equal(f.faces[: m.n_faces], m.faces)
    # The patch continues the torus (tube radius 1; the fan's centre, on the rim's plane, is at 0.83).
    inner = f.vertices[m.n_vertices :]
    tube = np.hypot(np.hypot(inner[:, 0], inner[:, 1]) - 3, inner[:, 2])
    assert (tube > 0.93).all() and (tube < 1.01).all() and tube.mean() > 0.95, tube
    g, rep_fan = m.filled(patch="fan")
    assert rep_fan["vertices_added"] == 1 and rep_fan["faces_added"] == 14
    # A flat grid's rim is no hole: its patch would double it.
    gx, gy = np.meshgrid(np.arange(5.0), np.arange(5.0))
    gv = np.stack([gx.ravel(), gy.ravel(), np.zeros(25)], 1)
    q = np.array([[i * 5 + j, i * 5 + j + 1, (i + 1) * 5 + j + 1, (i + 1) * 5 + j] for i in range(4) for j in range(4)])
    grid = slicekit.Mesh(gv, np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]]))
    same, rep = grid.filled()
    assert rep["too_large"] and rep["holes"] == 0 and same.n_faces == grid.n_faces and rep["patch_area_fraction"] > 0.4
    assert grid.filled(max_area_fraction=1)[1]["holes"] == 1
    # Two triangles sharing one corner: their rims meet there, not separate loops.
    bow = slicekit.Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0.0]]), np.array([[0, 1, 2], [0, 3, 4]]))
    same, rep = bow.filled()
    assert rep["ambiguous"] and rep["holes"] == 0 and same.n_faces == 2
    assert not m.filled()[1]["ambiguous"]
    with pytest.raises(ValueError, match="refined"):
        m.filled(patch="smooth")
    with pytest.raises(ValueError, match="fraction"):
        m.filled(max_area_fraction=float("nan"))


def test_face_origin_maps_triangles_past_dropped_zero_area_faces():
    v, f = torus(40, 20)
    # A zero-area sliver (three collinear points along an existing edge) in front.
    extra = np.array([v[0], (v[0] + v[1]) / 2, v[1]])
    v2 = np.concatenate([v, extra])
    n = len(v)
    f2 = np.concatenate([[[n, n + 1, n + 2]], f])
    m = slicekit.Mesh(v2, f2)
    assert m.n_faces == len(f)
    assert np.array_equal(m.face_origin(), np.arange(1, len(f) + 1))


def test_attribute_metric_carries_uvs():
    v, f = torus(80, 40)
    m = slicekit.Mesh(v, f)
    uv = v[:, :2] / 4.0  # a linear field: u = x/4, v = y/4
    pm = slicekit.ProgressiveMesh(m, uvs=uv, metric="attr")
    out = pm.extract(1000)
    assert out["uvs"].shape == (len(out["vertices"]), 2)
    assert np.abs(out["uvs"] - out["vertices"][:, :2] / 4.0).max() < 0.02
    assert "uvs" not in slicekit.ProgressiveMesh(m).extract(1000)


def test_transfer_skeleton_follows_a_pose_and_keeps_the_structure(tmp_path):
    m = slicekit.Mesh.load(TRICERATOPS)
    v = np.array(m.vertices)
    f = np.array(m.faces)
    s = slicekit.skeleton(m)
    size = float(np.ptp(v, axis=0).max())
    # A rigid motion carries every node exactly.
    a = 0.7
    rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    moved = slicekit.Mesh(v @ rot.T + [1.0, -2.0, 0.5], f)
    t = slicekit.transfer_skeleton(s, m, moved)
    assert np.abs(t["positions"] - (s["positions"] @ rot.T + [1.0, -2.0, 0.5])).max() < 1e-9 * size
    for key in ("edges", "vertex_to_node", "node_branch"):
        assert np.array_equal(t[key], s[key])
    assert t["branches"] == s["branches"]
    assert sum(t["report"].values()) == len(s["radius"]) and t["report"]["sliced"] > 0.9 * len(s["radius"])
    # A smooth bend about z (angle growing along x) moves the nodes as it moves
    # the points of space they stand on: 95 % land within a quarter of r.
    lo, hi = v[:, 0].min(), v[:, 0].max()

    def bend(p):
        ang = 0.8 * (p[:, 0] - lo) / (hi - lo)
        rad = p[:, 1] + size
        return np.stack([rad * np.sin(ang) + lo, rad * np.cos(ang) - size, p[:, 2]], -1)

    t = slicekit.transfer_skeleton(s, m, slicekit.Mesh(bend(v), f))
    err = np.linalg.norm(t["positions"] - bend(s["positions"]), axis=1) / s["radius"]
    assert np.mean(err <= 0.25) >= 0.95, np.percentile(err, [50, 95, 99])
    # The CLI's JSON works as the reference too, and gives the same result.
    if CLI.exists():
        out = tmp_path / "k.json"
        subprocess.run([str(CLI), "skeleton", str(TRICERATOPS), "-o", str(out)], check=True)
        import json

        tj = slicekit.transfer_skeleton(json.loads(out.read_text()), m, slicekit.Mesh(bend(v), f))
        assert np.array_equal(tj["positions"], t["positions"])
    # Another mesh, or no skeleton, is refused with the library's message.
    tv, tf = torus(48, 16)
    with pytest.raises(slicekit.SliceKitError, match="two poses of one mesh"):
        slicekit.transfer_skeleton(s, m, slicekit.Mesh(tv, tf))
    with pytest.raises(ValueError, match="not a skeleton"):
        slicekit.transfer_skeleton({"positions": s["positions"]}, m, moved)
    bad = dict(s, vertex_to_node=s["vertex_to_node"][:-1])
    with pytest.raises(slicekit.SliceKitError, match="maps"):
        slicekit.transfer_skeleton(bad, m, moved)
