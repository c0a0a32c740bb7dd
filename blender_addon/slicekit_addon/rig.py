"""The skeleton as a rig: the mirror plane and mirrored limbs (.L / .R), bone names,
skin weights and the raw edge mesh."""

import bpy
import numpy as np
from mathutils import Matrix

from .attributes import _surface_map


# A mirrored limb's colour: .L blue, .R red (Blender's theme colour sets).
_SIDE_PALETTE = {".L": "THEME04", ".R": "THEME01"}


def _side(name):
    """``".L"`` / ``".R"`` for a mirrored limb's bone (`_bone_names`), else None."""
    return next((side for side in _SIDE_PALETTE if side in name), None)


def _side_groups(arm_ob):
    """Blender 3.x (no bone colours): the mirrored limbs' pose bones in the bone groups "Left"
    and "Right", in the colours 4.0+ gives them."""
    pose = arm_ob.pose
    if pose is None or not hasattr(pose, "bone_groups"):
        return
    groups = {}
    for pb in pose.bones:
        side = _side(pb.name)
        if side is None:
            continue
        if side not in groups:
            groups[side] = pose.bone_groups.new(name="Left" if side == ".L" else "Right")
            groups[side].color_set = _SIDE_PALETTE[side]
        pb.bone_group = groups[side]


def _tip(branch, adj):
    """The tip (degree-1 end) of a junction-to-tip branch, else None."""
    return next((int(x) for x in (branch[0], branch[-1]) if len(adj[int(x)]) == 1), None) if len(branch) else None


def _mirror_plane(co, tris):
    """The shape's mirror plane, if it has one (a character modelled in its rest pose):
    ``(point, unit normal)`` of the principal plane through the centroid whose reflection
    maps a sample of the vertices within two mean edge lengths, on average, of the nearest
    vertex — the best of the three — or None; snapped to the axis plane (through the origin
    or the centroid) within 3° of it when that fits within 10 % as well. The normal's
    largest component is positive."""
    from mathutils import kdtree

    if len(co) < 8 or len(tris) == 0:
        return None
    c = co.mean(0)
    x = co - c
    _, _, axes = np.linalg.svd(x[:: max(1, len(x) // 20000)], full_matrices=False)
    e = co[tris[:, [1, 2, 0]]] - co[tris]
    edge = float(np.linalg.norm(e, axis=2).mean())
    # At most 200 k vertices in the tree (every stride-th: their spacing grows as √stride).
    stride = max(1, -(-len(co) // 200_000))
    kept = co[::stride]
    tree = kdtree.KDTree(len(kept))
    for i, q in enumerate(kept):
        tree.insert(q, i)
    tree.balance()
    sample = co[:: max(1, len(co) // 2000)]

    def mismatch(p, n):
        mirrored = sample - 2.0 * np.outer((sample - p) @ n, n)
        return float(np.mean([tree.find(q)[2] for q in mirrored]))

    best = None
    for n in axes:
        d = mismatch(c, n)
        if d < 2.0 * edge * np.sqrt(stride) and (best is None or d < best[0]):
            best = (d, c, n)
    if best is None:
        return None
    d, p, n = best
    n = n if n[np.argmax(np.abs(n))] > 0 else -n
    # A mesh modelled about an axis plane (X = 0, say) keeps it exactly, when it fits as
    # well: within 3° of the found normal, through the origin or the centroid.
    axis = np.eye(3)[int(np.argmax(np.abs(n)))]
    if n @ axis > np.cos(np.radians(3.0)):
        snapped = [(mismatch(q, axis), q, axis) for q in (np.zeros(3), (c @ axis) * axis)]
        fit = min(snapped, key=lambda t: t[0])
        if fit[0] <= 1.1 * d:
            return fit[1], fit[2]
    return p, n


def _mirror_frame(plane, world):
    """The armature's frame for a mirror plane ``(point, unit normal)`` (`_mirror_plane`), in
    the mesh's space: ``(rotation, origin)``, the rotation's columns the frame's X, Y and Z.
    X is the plane's normal (so the ``.L`` side is +X, as Blender names sides), Z the mesh's
    up (its Z, or its Y when the plane is nearly horizontal — a Y-up import) made
    perpendicular to X, the origin the mesh's origin projected onto the plane (a mesh
    modelled about X = 0 keeps its frame). On an unevenly scaled object only a frame whose
    axes are the mesh's own (the plane snapped to an axis plane) is kept: any other would
    shear the armature, which Blender's object matrix cannot hold; then None."""
    if plane is None:
        return None
    c, n = (np.asarray(v, dtype=float) for v in plane)
    up = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.7 else np.array([0.0, 1.0, 0.0])
    z = up - (up @ n) * n
    z /= np.linalg.norm(z)
    rot = np.column_stack([n, np.cross(z, n), z])
    scale = np.abs(np.asarray(world.to_scale(), dtype=float))
    axis_aligned = bool(np.all((np.abs(rot) < 1e-12) | (np.abs(np.abs(rot) - 1.0) < 1e-12)))
    if np.ptp(scale) > 1e-6 * scale.max() and not axis_aligned:
        return None
    return rot, (c @ n) * n


def _mirror_sides(co, pos, adj, branches, plane):
    """The junction-to-tip branches whose tips mirror each other across the shape's mirror
    plane (`_mirror_plane`): ``{branch: (".L" or ".R", its twin)}`` — two tips on opposite
    sides, each the other's nearest mirror image, the mismatch less than their distance
    across the plane and than a quarter of the bounding-box diagonal, both more than 1 % of
    it off the plane (a head or a tail on the plane stays unpaired); ``.L`` on the side the
    plane's normal points to (Blender's left for a character facing −Y along a normal +X).
    {} when the shape has no mirror plane (`plane` None)."""
    if plane is None:
        return {}
    c, n = plane
    tol = 0.25 * float(np.linalg.norm(co.max(0) - co.min(0)))
    tips = {i: np.asarray(pos[t], dtype=float) for i, b in enumerate(branches) if (t := _tip(b, adj)) is not None}
    side = {i: float((t - c) @ n) for i, t in tips.items()}
    near = {}
    for i, t in tips.items():
        m = t - 2.0 * side[i] * n
        near[i] = min(((float(np.linalg.norm(tips[j] - m)), j) for j in tips if j != i), default=(np.inf, None))
    out = {}
    for i, (d, j) in near.items():
        if j is None or near[j][1] != i or side[i] * side[j] >= 0:
            continue
        if d < min(tol, abs(side[i]) + abs(side[j])) and min(abs(side[i]), abs(side[j])) > 0.04 * tol:
            out[i] = (".L" if side[i] > 0 else ".R", j)
    return out


def _bone_names(order, is_key, head, adj, branches, sides=None):
    """The name of the bone ending at each key node other than the root, after the branch
    (the core's junction-to-tip or junction-to-junction chain) it lies on: ``limb03``,
    ``limb03.001``, ``limb03.002``, … outwards from the root along a junction-to-tip chain,
    ``trunk01``, … along a junction-to-junction one (Rigify's ``spine``, ``spine.001`` style).
    Branches are numbered in the order the armature reaches them from its root (the
    thickest node), limbs and trunks apart. Mirrored limbs (`sides`, `_mirror_sides`) share
    a number and carry ``.L`` / ``.R`` (``limb02.L``, ``limb02.L.001``, …), so that Blender's
    X-mirror posing and Paste Flipped pair them. A bone on no branch keeps its node ids,
    ``bone_<head>_<tail>``."""
    sides = sides or {}
    members = [set(int(x) for x in b) for b in branches]
    tip_chain = [_tip(b, adj) is not None for b in branches]
    interior = {}
    for i, b in enumerate(branches):
        for x in b[1:-1]:
            interior[int(x)] = i
    number, count, seq, names = {}, {"limb": 0, "trunk": 0}, {}, {}
    for v in order[1:]:
        if not is_key[v]:
            continue
        h = head[v]
        i = interior.get(v, interior.get(h))
        if i is None:
            i = next((j for j, m in enumerate(members) if v in m and h in m), None)
        if i is None:
            names[v] = f"bone_{h}_{v}"
            continue
        if i not in number:
            kind = "limb" if tip_chain[i] else "trunk"
            suffix, twin = sides.get(i, ("", None))
            if twin in number:
                number[i] = number[twin][:-2] + suffix
            else:
                count[kind] += 1
                number[i] = f"{kind}{count[kind]:02d}{suffix}"
        k = seq.get(i, 0)
        seq[i] = k + 1
        names[v] = number[i] if k == 0 else f"{number[i]}.{k:03d}"
    return names


def _bone_weights(order, parent, adj, is_key, acc, head, bone_at, blend):
    """Per skeleton node, {bone: weight}: the node's own bone, blended across each joint
    with the neighbouring bone (the parent bone near a bone's head, the single child bone
    near its tail) over `blend` × the bone's length, 0.5 / 0.5 at the joint node itself."""
    k = len(parent)
    own = [None] * k  # the bone a node lies on: its own chain's, ending at the next key below
    for v in reversed(order):
        if is_key[v] and v in bone_at:
            own[v] = bone_at[v]
        else:
            below = [w for w in adj[v] if parent[w] == v]
            own[v] = next((own[w] for w in below if own[w]), None)
    tail_of = {b: v for v, b in bone_at.items()}
    head_of = {b: head[v] for v, b in bone_at.items()}
    length = {b: max(acc[v], 1e-12) for v, b in bone_at.items()}
    children = {}
    for v, b in bone_at.items():
        children.setdefault(head[v], []).append(b)
    weights = []
    for v in range(k):
        b = own[v]
        if b is None:
            weights.append({})
            continue
        w = {b: 1.0}
        if blend > 0:
            L = length[b]
            along = L if v == tail_of[b] else (0.0 if v == head_of[b] else acc[v])
            up = bone_at.get(head_of[b])  # the parent bone, ending where b starts
            if up is not None and along < blend * L:
                t = 0.5 * (1.0 - along / (blend * L))
                w[up] = w.get(up, 0.0) + t
                w[b] -= t
            down = children.get(tail_of[b], [])
            if len(down) == 1 and L - along < blend * L:
                t = 0.5 * (1.0 - (L - along) / (blend * L))
                w[down[0]] = w.get(down[0], 0.0) + t
                w[b] -= t
        weights.append(w)
    return weights


def _skin(ob, arm_ob, v2n, order, parent, adj, is_key, acc, head, bone_at, blend):
    """One vertex group per bone, weights from the skeleton-to-surface map smoothed across
    joints (`_bone_weights`), and an Armature modifier."""
    node_w = _bone_weights(order, parent, adj, is_key, acc, head, bone_at, blend)
    per_bone = {}
    for node in np.unique(v2n):
        verts = np.nonzero(v2n == node)[0]
        for bone, w in node_w[int(node)].items():
            if w > 1e-3:
                q = round(w * 64) / 64  # VertexGroup.add takes one weight per call: bucket them
                per_bone.setdefault(bone, {}).setdefault(q, []).append(verts)
    for bone, buckets in per_bone.items():
        vg = ob.vertex_groups.get(bone) or ob.vertex_groups.new(name=bone)
        for q, parts in buckets.items():
            vg.add(np.concatenate(parts).tolist(), float(q), "REPLACE")
    mod = ob.modifiers.new("SliceKit skeleton", "ARMATURE")
    mod.object = arm_ob
    # Parent the mesh to the armature, keeping where it is.
    world = ob.matrix_world.copy()
    ob.parent = arm_ob
    ob.matrix_parent_inverse = arm_ob.matrix_world.inverted()
    ob.matrix_world = world


def _edge_mesh_object(context, ob, pos, edges):
    """The raw skeleton as a mesh of vertices and edges (no faces)."""
    me = bpy.data.meshes.new(ob.name + "_skeleton_edges")
    me.from_pydata([tuple(p) for p in pos], [tuple(map(int, e)) for e in edges], [])
    me.update()
    eo = bpy.data.objects.new(ob.name + "_skeleton_edges", me)
    eo.matrix_world = ob.matrix_world.copy()
    context.collection.objects.link(eo)
    return eo


def build_armature(context, ob, s, co, tris, length, mirror_align=True, skin=True, blend=0.25, edge_mesh=False, reference=None):
    """The armature of skeleton `s` (``slicekit.skeleton``'s result) for mesh object `ob`
    (object-space `co`, `tris`), linked into the context's collection: a chain of bones per
    branch, each about `length` long (0: one bone per skeleton edge), under a non-deforming
    ``root``; mirrored limbs named ``.L`` / ``.R`` and, with `mirror_align`, the armature's
    X = 0 on the mesh's mirror plane; the skeleton-to-surface map as mesh attributes; with
    `skin`, vertex groups and an Armature modifier. With `reference` — ``(positions, co)``: the
    skeleton `s` was carried from (``slicekit.transfer_skeleton``) and that pose's vertices —
    the bones are cut and named on the reference pose, so every pose carried from one
    reference gets the same bones (names, parents, chains), placed on its own nodes.
    Returns (bones, mirrored limb pairs, aligned)."""
    pos, edges, radius = s["positions"], s["edges"], s["radius"]
    ref_pos, ref_co = (pos, co) if reference is None else reference
    k = len(pos)
    adj = [[] for _ in range(k)]
    for a, b in edges:
        adj[int(a)].append(int(b))
        adj[int(b)].append(int(a))
    # Root the tree at the thickest node; bones point away from it. An armature is a
    # tree: of a cycle (genus > 0) one edge stays without a bone.
    root = int(np.argmax(radius)) if k else 0
    parent = [-1] * k
    order, seen = [root], {root}
    for v in order:
        for w in adj[v]:
            if w not in seen:
                seen.add(w)
                parent[w] = v
                order.append(w)
    # Key nodes end bones: junctions, tips, and every `length` along a chain.
    is_key, acc, head = [False] * k, [0.0] * k, [-1] * k
    is_key[root] = True
    for v in order[1:]:
        p = parent[v]
        d = float(np.linalg.norm(ref_pos[v] - ref_pos[p]))
        acc[v] = d if is_key[p] else acc[p] + d
        head[v] = p if is_key[p] else head[p]
        # A tree leaf of degree 2 (where a cycle of a genus > 0 skeleton closes) ends a bone too.
        leaf = not any(parent[w] == v for w in adj[v])
        is_key[v] = length == 0.0 or len(adj[v]) != 2 or acc[v] >= length or leaf
    plane = _mirror_plane(co, tris)
    ref_plane = plane if reference is None else _mirror_plane(ref_co, tris)
    sides = _mirror_sides(ref_co, ref_pos, adj, s["branches"], ref_plane)
    # The armature's frame in the mesh's space: its X = 0 on the mirror plane, or the
    # mesh's own frame. Bones are placed in it (`local`); the scene sees the same bones.
    frame = _mirror_frame(plane, ob.matrix_world) if mirror_align and sides and plane is not None else None
    rot, origin = (np.eye(3), np.zeros(3)) if frame is None else frame
    local = (np.asarray(pos, dtype=float).reshape(-1, 3) - origin) @ rot
    arm = bpy.data.armatures.new(ob.name + "_skeleton")
    arm_ob = bpy.data.objects.new(ob.name + "_skeleton", arm)
    to_mesh = np.eye(4)
    to_mesh[:3, :3], to_mesh[:3, 3] = rot, origin
    arm_ob.matrix_world = ob.matrix_world @ Matrix(to_mesh.tolist())
    context.collection.objects.link(arm_ob)
    prev_active = context.view_layer.objects.active
    context.view_layer.objects.active = arm_ob
    bpy.ops.object.mode_set(mode="EDIT")
    bone_at = {}  # key node -> name of the bone ending there
    names = _bone_names(order, is_key, head, adj, s["branches"], sides)
    # One parentless bone, `root`, at the thickest node (moved onto the mirror plane when
    # the armature is aligned to it), pointing up the armature's Z: the chains that start
    # there hang from it, so moving it moves the whole rig (it deforms nothing itself).
    top = arm.edit_bones.new("root")
    at = local[root].copy() if k else np.zeros(3)
    if frame is not None:  # a centre bone: on the mirror plane
        at[0] = 0.0
    top.head = tuple(at)
    up = float(length) if length > 0 else 2.0 * float(radius[root]) if k else 1.0
    top.tail = (top.head[0], top.head[1], top.head[2] + max(up, 1e-4))
    top.use_deform = False
    for v in order[1:]:
        if not is_key[v]:
            continue
        h = head[v]
        eb = arm.edit_bones.new(names[v])
        eb.head = tuple(local[h])
        eb.tail = tuple(local[v])
        # Envelopes from the nodes' radii (MSP / 2π), for Blender's own envelope skinning
        # (Parent ▸ With Envelope Weights) and the Envelope display.
        eb.head_radius, eb.tail_radius = float(radius[h]), float(radius[v])
        eb.envelope_distance = 0.5 * max(float(radius[h]), float(radius[v]))
        if eb.length < 1e-9:
            eb.tail = (local[v][0], local[v][1], local[v][2] + 1e-4)
        # Mirrored limbs coloured by side (Blender 4.0+ bone colours).
        side = _side(eb.name)
        if side and hasattr(eb, "color"):
            eb.color.palette = _SIDE_PALETTE[side]
        if h in bone_at:
            eb.parent = arm.edit_bones[bone_at[h]]
            eb.use_connect = True
        else:
            eb.parent = top
        bone_at[v] = eb.name
    bpy.ops.object.mode_set(mode="OBJECT")
    _surface_map(ob.data, s["vertex_to_node"], s["node_branch"], len(s["branches"]))
    # Only now: with X-Axis Mirror on, placing a .L bone would move its .R twin onto
    # its mirror image.
    arm.use_mirror_x = frame is not None
    _side_groups(arm_ob)
    if skin and bone_at:
        _skin(ob, arm_ob, s["vertex_to_node"], order, parent, adj, is_key, acc, head, bone_at, blend)
    if edge_mesh:
        _edge_mesh_object(context, ob, pos, edges)
    context.view_layer.objects.active = prev_active
    return len(bone_at), len(sides) // 2, frame is not None
