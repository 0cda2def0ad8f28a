#!/usr/bin/env python3
"""Writes the meshed generic hand of glovemap's tests: ../generic-hand's URDF
with a visual mesh on the palm and on every link that has a length, each a box
around the link's segment (from its joint to the next joint or the pad), in the
three formats glovemap reads: binary and ASCII STL, OBJ, COLLADA. The test
checks that each box lands on its segment in every pose. Run from this folder;
the outputs are checked in."""
import struct

def box(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = [(x, y, z) for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)]
    # Outward windings (counter-clockwise seen from outside).
    f = [(0, 2, 1), (1, 2, 3), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4),
         (2, 6, 3), (3, 6, 7), (0, 4, 2), (2, 4, 6), (1, 3, 5), (3, 7, 5)]
    return v, f

def normal(v, t):
    a, b, c = (v[i] for i in t)
    u = [b[k] - a[k] for k in range(3)]
    w = [c[k] - a[k] for k in range(3)]
    return (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])

def stl_binary(path, v, f):
    with open(path, "wb") as o:
        o.write(b"glovemap test box".ljust(80, b" "))
        o.write(struct.pack("<I", len(f)))
        for t in f:
            o.write(struct.pack("<3f", *normal(v, t)))
            for i in t:
                o.write(struct.pack("<3f", *v[i]))
            o.write(b"\0\0")

def stl_ascii(path, v, f):
    with open(path, "w") as o:
        o.write("solid box\n")
        for t in f:
            o.write("  facet normal %g %g %g\n    outer loop\n" % normal(v, t))
            for i in t:
                o.write("      vertex %.9g %.9g %.9g\n" % v[i])
            o.write("    endloop\n  endfacet\n")
        o.write("endsolid box\n")

def obj(path, v, f):
    with open(path, "w") as o:
        o.write("# glovemap test box, mm\n")
        for p in v:
            o.write("v %.9g %.9g %.9g\n" % p)
        for t in f:
            o.write("f %d %d %d\n" % tuple(i + 1 for i in t))

def dae(path, v, f):
    pos = " ".join("%.9g" % c for p in v for c in p)
    tri = " ".join(str(i) for t in f for i in t)
    with open(path, "w") as o:
        o.write(f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="box" name="box">
      <mesh>
        <source id="box-pos">
          <float_array id="box-pos-array" count="{3 * len(v)}">{pos}</float_array>
          <technique_common>
            <accessor source="#box-pos-array" count="{len(v)}" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="box-vtx"><input semantic="POSITION" source="#box-pos"/></vertices>
        <triangles count="{len(f)}">
          <input semantic="VERTEX" source="#box-vtx" offset="0"/>
          <p>{tri}</p>
        </triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene">
      <node id="box-node"><instance_geometry url="#box"/></node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
""")

W = 0.006
# link: (file, writer, length m, units scale of the file, visual origin z (m))
links = {
    "t2": ("t2.stl", stl_binary, 0.042, 1.0, 0.0),
    "t4": ("t4.obj", obj, 0.035, 1000.0, 0.0),
    # Centred on its own frame and put on the segment by the visual origin.
    "t5": ("t5.dae", dae, 0.030, 1.0, 0.015),
    "f2": ("f2.stl", stl_ascii, 0.050, 1.0, 0.0),
    "f3": ("f3.stl", stl_binary, 0.028, 1.0, 0.0),
    "f4": ("f4.obj", obj, 0.028, 1000.0, 0.0),
}
urdf = open("../generic-hand/gripper.urdf").read()
urdf = urdf.replace("A generic two-digit hand", "The meshed generic hand (make.py): a generic two-digit hand")
for name, (file, write, length, units, z) in links.items():
    if z:
        lo, hi = (-W, -W, -length / 2), (W, W, length / 2)
    else:
        lo, hi = (-W, -W, 0.0), (W, W, length)
    v, f = box(lo, hi)
    write("meshes/" + file, [tuple(c * units for c in p) for p in v], f)
    scale = "0.001 0.001 0.001" if units != 1.0 else "1 1 1"
    mesh = (f'<origin xyz="0 0 {z}" rpy="0 0 0.4"/>'
            f'<geometry><mesh filename="package://gripper_description/meshes/{file}" scale="{scale}"/></geometry>')
    # The distal thumb link's collision is its box too: a capsule radius
    # from its convex hull, 6 * sqrt(2) mm (the box's corners).
    collision = f'<collision>{mesh}</collision>' if name == "t5" else ""
    vis = f'<link name="{name}"><visual>{mesh}</visual>{collision}</link>'
    urdf = urdf.replace(f'<link name="{name}"/>', vis)
# The palm: a slab below the finger bases, hanging from `base` itself.
v, f = box((-0.045, -0.012, 0.0), (0.045, 0.012, 0.085))
dae("meshes/palm.dae", v, f)
urdf = urdf.replace('<link name="base"/>',
    '<link name="base"><visual><origin xyz="0 0 0.01"/><geometry>'
    '<mesh filename="package://gripper_description/meshes/palm.dae"/></geometry></visual></link>')
open("gripper.urdf", "w").write(urdf)
binding = open("../generic-hand/gripper.binding.toml").read()
binding = binding.replace('name = "generic-gripper"', 'name = "meshed-gripper"')
open("gripper.binding.toml", "w").write("# Written by make.py from ../generic-hand.\n" + binding)
