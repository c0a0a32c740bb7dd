"""Helpers shared by the headless Blender scripts."""

import bpy


def load_off(path):
    with open(path) as f:
        toks = [l for l in f.read().split("\n") if l.strip() and not l.startswith("#")]
    assert toks[0].strip() == "OFF"
    nv, nf = map(int, toks[1].split()[:2])
    verts = [tuple(map(float, l.split()[:3])) for l in toks[2:2 + nv]]
    faces = [tuple(map(int, l.split()[1:])) for l in toks[2 + nv:2 + nv + nf]]
    me = bpy.data.meshes.new("triceratops")
    me.from_pydata(verts, [], faces)
    me.update()
    ob = bpy.data.objects.new("triceratops", me)
    bpy.context.collection.objects.link(ob)
    return ob
