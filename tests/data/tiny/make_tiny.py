#!/usr/bin/env python3
"""Writes the binary test files of tests/data/tiny and tests/data/bad.

Python 3 standard library only. Run from anywhere: `python3 tests/data/tiny/make_tiny.py`.
The output is deterministic, and the generated files are committed beside this script;
the tests read the committed files, they never run this script.
"""
import base64
import json
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
BAD = os.path.join(os.path.dirname(HERE), "bad")

# Unit cube: vertex i is at (i&1, (i>>1)&1, (i>>2)&1); sides are outward counter-clockwise.
CUBE_SIDES = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]


def cube_vertex(i):
    return (float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1))


def write(path, data):
    with open(path, "wb") as f:
        f.write(data)


# ---- PNG (2x2 RGB, stored with zlib) --------------------------------------------------
def png_2x2():
    def chunk(kind, payload):
        return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload) & 0xFFFFFFFF)

    rows = b"\x00" + bytes([255, 0, 0, 0, 255, 0]) + b"\x00" + bytes([0, 0, 255, 255, 255, 255])
    ihdr = struct.pack(">IIBBBBB", 2, 2, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b"")


# ---- PLY ----------------------------------------------------------------------------
def cube_ply(endian):
    """Binary cube: float xyz, an unknown double, uchar RGBA; an unknown element with a
    list between vertex and face; faces with a material_index and an unknown float list."""
    e = "<" if endian == "little" else ">"
    header = "\n".join([
        "ply",
        f"format binary_{endian}_endian 1.0",
        "comment unit cube written by make_tiny.py",
        "element vertex 8",
        "property float x", "property float y", "property float z",
        "property double quality",
        "property uchar red", "property uchar green", "property uchar blue", "property uchar alpha",
        "element extra 2",
        "property ushort a",
        "property list int short b",
        "element face 6",
        "property list uchar int vertex_indices",
        "property int material_index",
        "property list uchar float unknown_list",
        "end_header",
    ]) + "\n"
    body = b""
    for i in range(8):
        x, y, z = cube_vertex(i)
        body += struct.pack(e + "fffd", x, y, z, 0.25 * i)
        body += bytes([int(x) * 255, int(y) * 255, int(z) * 255, 128])
    for k in range(2):
        body += struct.pack(e + "Hi", 7 + k, 3) + struct.pack(e + "hhh", 1, 2, 3)
    for k, side in enumerate(CUBE_SIDES):
        body += struct.pack(e + "B4i", 4, *side)
        body += struct.pack(e + "i", 5 if k < 3 else 2)
        body += struct.pack(e + "B2f", 2, 1.5, -2.5)
    return header.encode("ascii") + body


# ---- STL ----------------------------------------------------------------------------
def cube_stl():
    # The header starts with "solid" on purpose: binary detection must go by size.
    header = b"solid binary cube written by make_tiny.py".ljust(80, b" ")
    tris = []
    for side in CUBE_SIDES:
        a, b, c, d = side
        tris += [(a, b, c), (a, c, d)]
    body = struct.pack("<I", len(tris))
    for t in tris:
        body += struct.pack("<3f", 0.0, 0.0, 0.0)  # facet normal, ignored by the reader
        for v in t:
            body += struct.pack("<3f", *cube_vertex(v))
        body += struct.pack("<H", 0)
    return header + body


# ---- glTF ---------------------------------------------------------------------------
class Bin:
    """Accumulates a binary buffer with 4-byte aligned buffer views."""

    def __init__(self):
        self.data = b""
        self.views = []

    def view(self, payload, stride=None):
        while len(self.data) % 4:
            self.data += b"\x00"
        v = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(payload)}
        if stride:
            v["byteStride"] = stride
        self.views.append(v)
        self.data += payload
        return len(self.views) - 1


def glb(doc, binary):
    js = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    js += b" " * (-len(js) % 4)
    binary += b"\x00" * (-len(binary) % 4)
    total = 12 + 8 + len(js) + 8 + len(binary)
    return (struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<I4s", len(js), b"JSON") + js +
            struct.pack("<I4s", len(binary), b"BIN\x00") + binary)


def scene_glb():
    """Two nodes (the second translated, rotated 90 degrees about z and scaled by 2) share a
    mesh of two primitives with different materials: a textured indexed quad with every
    attribute, and a plain triangle."""
    b = Bin()
    quad = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    # POSITION and NORMAL interleaved (stride 24).
    inter = b"".join(struct.pack("<3f3f", *p, 0.0, 0.0, 1.0) for p in quad)
    v_inter = b.view(inter, stride=24)
    v_uv0 = b.view(b"".join(struct.pack("<2f", p[0], 1 - p[1]) for p in quad))
    v_uv1 = b.view(b"".join(struct.pack("<2H", 65535 * int(p[0]), 65535 * int(p[1])) for p in quad))
    v_col = b.view(bytes([255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 0]))
    v_joint = b.view(bytes([1, 2, 3, 4] * 4))
    v_weight = b.view(struct.pack("<4f", 0.5, 0.25, 0.125, 0.125) * 4)
    v_idx = b.view(struct.pack("<6H", 0, 1, 2, 0, 2, 3))
    v_tri = b.view(b"".join(struct.pack("<3f", *p) for p in [(2, 0, 0), (3, 0, 0), (2, 1, 0)]))
    png = png_2x2()
    v_png = b.view(png)
    acc = [
        {"bufferView": v_inter, "byteOffset": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
        {"bufferView": v_inter, "byteOffset": 12, "componentType": 5126, "count": 4, "type": "VEC3"},
        {"bufferView": v_uv0, "componentType": 5126, "count": 4, "type": "VEC2"},
        {"bufferView": v_uv1, "componentType": 5123, "normalized": True, "count": 4, "type": "VEC2"},
        {"bufferView": v_col, "componentType": 5121, "normalized": True, "count": 4, "type": "VEC4"},
        {"bufferView": v_joint, "componentType": 5121, "count": 4, "type": "VEC4"},
        {"bufferView": v_weight, "componentType": 5126, "count": 4, "type": "VEC4"},
        {"bufferView": v_idx, "componentType": 5123, "count": 6, "type": "SCALAR"},
        {"bufferView": v_tri, "componentType": 5126, "count": 3, "type": "VEC3", "min": [2, 0, 0], "max": [3, 1, 0]},
    ]
    s = 0.7071067811865476
    doc = {
        "asset": {"version": "2.0", "generator": "make_tiny.py"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [
            {"mesh": 0, "name": "plain"},
            {"mesh": 0, "name": "moved", "translation": [0, 0, 2], "rotation": [0, 0, s, s], "scale": [2, 2, 2]},
        ],
        "meshes": [{"primitives": [
            {"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2, "TEXCOORD_1": 3, "COLOR_0": 4,
                            "JOINTS_0": 5, "WEIGHTS_0": 6}, "indices": 7, "material": 0, "mode": 4},
            {"attributes": {"POSITION": 8}, "material": 1},
        ]}],
        "materials": [
            {"name": "textured", "pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0.25, 1],
             "baseColorTexture": {"index": 0, "texCoord": 1}, "metallicFactor": 0.25, "roughnessFactor": 0.5}},
            {"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1]}, "doubleSided": True},
        ],
        "textures": [{"source": 0}],
        "images": [{"bufferView": v_png, "mimeType": "image/png"}],
        "accessors": acc,
        "bufferViews": b.views,
        "buffers": [{"byteLength": len(b.data) + (-len(b.data) % 4)}],
    }
    return glb(doc, b.data)


def scene_gltf():
    """A .gltf with an external .bin: a triangle strip (mode 5) of four vertices drawn by a
    mirrored node (scale -1 in x, so the winding must be flipped) and by a node nested
    under a translated parent (matrix transform)."""
    b = Bin()
    strip = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)]
    v_pos = b.view(b"".join(struct.pack("<3f", *p) for p in strip))
    v_nrm = b.view(struct.pack("<3f", 0, 0, 1) * 4)
    v_uv = b.view(b"".join(struct.pack("<2f", p[0], p[1]) for p in strip))
    doc = {
        "asset": {"version": "2.0", "generator": "make_tiny.py"},
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [
            {"mesh": 0, "scale": [-1, 1, 1]},
            {"translation": [0, 0, 5], "children": [2]},
            {"mesh": 0, "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 10, 0, 1]},
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "material": 0, "mode": 5}]}],
        "materials": [{"name": "checker", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": "checker.png"}],
        "accessors": [
            {"bufferView": v_pos, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": v_nrm, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": v_uv, "componentType": 5126, "count": 4, "type": "VEC2"},
        ],
        "bufferViews": b.views,
        "buffers": [{"uri": "scene.bin", "byteLength": len(b.data)}],
    }
    return json.dumps(doc, indent=1).encode("utf-8") + b"\n", b.data


def accessor_range_gltf():
    """A POSITION accessor of 10 elements over a 36-byte buffer (room for 3)."""
    data = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    uri = "data:application/octet-stream;base64," + base64.b64encode(data).decode("ascii")
    doc = {
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 10, "type": "VEC3"}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}],
        "buffers": [{"uri": uri, "byteLength": 36}],
    }
    return json.dumps(doc, indent=1).encode("utf-8") + b"\n"


def main():
    write(os.path.join(HERE, "checker.png"), png_2x2())
    write(os.path.join(HERE, "cube_le.ply"), cube_ply("little"))
    write(os.path.join(HERE, "cube_be.ply"), cube_ply("big"))
    write(os.path.join(HERE, "cube.stl"), cube_stl())
    write(os.path.join(HERE, "scene.glb"), scene_glb())
    gltf, bin_data = scene_gltf()
    write(os.path.join(HERE, "scene.gltf"), gltf)
    write(os.path.join(HERE, "scene.bin"), bin_data)

    ply = cube_ply("little")
    write(os.path.join(BAD, "truncated.ply"), ply[:len(ply) - 30])  # cut inside the faces
    stl = cube_stl()
    write(os.path.join(BAD, "truncated.stl"), stl[:84 + 50 * 5 + 17])
    g = scene_glb()
    write(os.path.join(BAD, "truncated.glb"), g[:len(g) - 100])  # cut inside the BIN chunk
    write(os.path.join(BAD, "accessor_range.gltf"), accessor_range_gltf())


if __name__ == "__main__":
    main()
