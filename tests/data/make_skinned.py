#!/usr/bin/env python3
"""Writes skinned_cylinder.gltf: an open tube (radius 0.2, height 2, 24 segments, 41 rings)
skinned to two joints, the lower half to joint 0 and the upper half to joint 1 with a blend
over y in [0.8, 1.2]. A test model for partitions by dominant joint (issue 8). Deterministic;
run from this directory: python3 make_skinned.py"""
import base64, json, math, struct

SEG, RINGS, R, H = 24, 41, 0.2, 2.0
pos, joints, weights, idx = [], [], [], []
for r in range(RINGS):
    y = H * r / (RINGS - 1)
    t = min(1.0, max(0.0, (y - 0.8) / 0.4))
    w1 = t * t * (3 - 2 * t)
    for s in range(SEG):
        a = 2 * math.pi * s / SEG
        pos += [R * math.cos(a), y, R * math.sin(a)]
        joints += [0, 1, 0, 0]
        weights += [1 - w1, w1, 0.0, 0.0]
for r in range(RINGS - 1):
    for s in range(SEG):
        a, b = r * SEG + s, r * SEG + (s + 1) % SEG
        c, d = a + SEG, b + SEG
        idx += [a, c, b, b, c, d]
n = RINGS * SEG
blob = struct.pack("<%df" % len(pos), *pos)
off_j = len(blob); blob += struct.pack("<%dH" % len(joints), *joints)
off_w = len(blob); blob += struct.pack("<%df" % len(weights), *weights)
off_i = len(blob); blob += struct.pack("<%dI" % len(idx), *idx)
mins = [min(pos[k::3]) for k in range(3)]
maxs = [max(pos[k::3]) for k in range(3)]
gltf = {
    "asset": {"version": "2.0", "generator": "semisimp tests/data/make_skinned.py"},
    "scene": 0, "scenes": [{"nodes": [0, 1]}],
    "nodes": [{"mesh": 0, "skin": 0}, {"name": "lower", "children": [2]},
              {"name": "upper", "translation": [0, 1, 0]}],
    "skins": [{"joints": [1, 2]}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "JOINTS_0": 1, "WEIGHTS_0": 2}, "indices": 3}]}],
    "buffers": [{"byteLength": len(blob),
                 "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": off_j, "target": 34962},
                    {"buffer": 0, "byteOffset": off_j, "byteLength": off_w - off_j, "target": 34962},
                    {"buffer": 0, "byteOffset": off_w, "byteLength": off_i - off_w, "target": 34962},
                    {"buffer": 0, "byteOffset": off_i, "byteLength": len(blob) - off_i, "target": 34963}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": mins, "max": maxs},
                  {"bufferView": 1, "componentType": 5123, "count": n, "type": "VEC4"},
                  {"bufferView": 2, "componentType": 5126, "count": n, "type": "VEC4"},
                  {"bufferView": 3, "componentType": 5125, "count": len(idx), "type": "SCALAR"}],
}
with open("skinned_cylinder.gltf", "w") as f:
    json.dump(gltf, f, indent=1)
