"""Helpers shared by the headless Blender scripts."""

import bpy


def load_off(path, name=None):
    """An OFF file as a new mesh object named after the file (or `name`)."""
    import os

    name = name or os.path.basename(path).split(".")[0]
    with open(path) as f:
        toks = [l for l in f.read().split("\n") if l.strip() and not l.startswith("#")]
    assert toks[0].strip() == "OFF"
    nv, nf = map(int, toks[1].split()[:2])
    verts = [tuple(map(float, l.split()[:3])) for l in toks[2:2 + nv]]
    faces = [tuple(map(int, l.split()[1:])) for l in toks[2 + nv:2 + nv + nf]]
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    me.update()
    ob = bpy.data.objects.new(name, me)
    bpy.context.collection.objects.link(ob)
    return ob
