#!/usr/bin/env python3
"""Writes the generated files of tests/bad-inputs/ (the hand-made ones are committed as they are).
Deterministic: running it again gives the same bytes. Usage: python3 make_cases.py [DIR]"""
import base64, json, os, struct, sys

d = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))

def w(name, data):
    with open(os.path.join(d, name), 'wb') as f:
        f.write(data if isinstance(data, bytes) else data.encode())

# One triangle: 3 float positions (36 bytes) + 3 uint16 indices.
tri_pos = struct.pack('<9f', 0, 0, 0, 1, 0, 0, 0, 1, 0)
tri_idx = struct.pack('<3H', 0, 1, 2) + b'\0\0'
tri_buf = tri_pos + tri_idx

def gltf(nodes=None, scene_nodes=(0,), accessors=None, buffers=None, extra=None):
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": list(scene_nodes)}],
        "nodes": nodes if nodes is not None else [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": buffers if buffers is not None else
            [{"byteLength": len(tri_buf), "uri": "data:application/octet-stream;base64," + base64.b64encode(tri_buf).decode()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
        "accessors": accessors if accessors is not None else [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    }
    if extra: doc.update(extra)
    return json.dumps(doc, separators=(',', ':'))

good_acc1 = {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
w('gltf_accessor_past_buffer.gltf', gltf(accessors=[
    {"bufferView": 0, "componentType": 5126, "count": 100000, "type": "VEC3"}, good_acc1]))
w('gltf_accessor_no_view_huge.gltf', gltf(accessors=[
    {"componentType": 5126, "count": 4000000000, "type": "VEC3"}, good_acc1]))
w('gltf_index_out_of_range.gltf', gltf(accessors=[
    {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR", "byteOffset": 0}],
    buffers=[{"byteLength": 42, "uri": "data:application/octet-stream;base64," +
              base64.b64encode(tri_pos + struct.pack('<3H', 0, 1, 9)).decode()}]))
w('gltf_node_cycle.gltf', gltf(nodes=[{"children": [1]}, {"children": [2], "mesh": 0}, {"children": [0]}]))
w('gltf_node_self_child.gltf', gltf(nodes=[{"children": [0], "mesh": 0}]))
# 10^5 nodes each the only child of the one before: the walk must not recurse.
n = 100000
w('gltf_deep_nodes.gltf', gltf(nodes=[{"children": [i + 1]} for i in range(n - 1)] + [{"mesh": 0}, {"children": [0]}],
                               scene_nodes=(n - 1, n)))
# JSON nested 10^5 deep in "extras": a recursive JSON walk would overflow the stack.
w('gltf_deep_json.gltf', gltf(extra={"extras": 0}).replace('"extras":0', '"extras":' + '[' * n + ']' * n))
w('gltf_uri_parent.gltf', gltf(buffers=[{"byteLength": 42, "uri": "../../etc/passwd"}]))
w('gltf_uri_absolute.gltf', gltf(buffers=[{"byteLength": 42, "uri": "/etc/passwd"}]))
w('gltf_uri_deep_parent.gltf', gltf(buffers=[{"byteLength": 42, "uri": "../../../../../../../../../../../../etc/hostname"}]))
w('gltf_uri_missing.gltf', gltf(buffers=[{"byteLength": 42, "uri": "no-such-buffer.bin"}]))
# (gltf_huge_data_uri.gltf, 48 MiB, is written by test_cli_bad_inputs.cpp at run time.)
w('gltf_truncated.gltf', gltf()[:300])
w('gltf_nan_position.gltf', gltf(buffers=[{"byteLength": 44, "uri": "data:application/octet-stream;base64," +
    base64.b64encode(struct.pack('<9f', 0, 0, 0, float('nan'), 0, 0, 0, 1, 0) + tri_idx).decode()}]))

def glb(json_text, bin_bytes, json_len=None, bin_len=None, total=None):
    j = json_text.encode()
    j += b' ' * ((4 - len(j) % 4) % 4)
    b = bin_bytes + b'\0' * ((4 - len(bin_bytes) % 4) % 4)
    body = struct.pack('<II', json_len if json_len is not None else len(j), 0x4E4F534A) + j
    body += struct.pack('<II', bin_len if bin_len is not None else len(b), 0x004E4942) + b
    return struct.pack('<III', 0x46546C67, 2, total if total is not None else 12 + len(body)) + body

glb_json = gltf(buffers=[{"byteLength": len(tri_buf)}])
w('glb_json_chunk_huge.glb', glb(glb_json, tri_buf, json_len=0xFFFFFFF0))
w('glb_bin_chunk_huge.glb', glb(glb_json, tri_buf, bin_len=0x7FFFFFF0))
w('glb_total_length_lies.glb', glb(glb_json, tri_buf, total=0xFFFFFFFF))
w('glb_buffer_longer_than_bin.glb', glb(gltf(buffers=[{"byteLength": 1 << 30}]), tri_buf))

# Meshes.
w('off_huge_counts.off', 'OFF\n1000000000000 1000000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n')
w('off_nan.off', 'OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n')
w('off_negative_index.off', 'OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n')
w('obj_negative_index.obj', 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -7\n')
w('obj_truncated.obj', 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2')
w('obj_huge_polygon.obj', 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf ' + ' '.join(['1 2 3'] * 20000) + ' 99\n')
w('ply_ascii_truncated.ply', 'ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n'
  'property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1')
w('ply_negative_count.ply', 'ply\nformat ascii 1.0\nelement vertex -3\nproperty float x\nproperty float y\n'
  'property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n3 0 1 2\n')
hdr = ('ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n'
       'property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n').encode()
w('ply_list_count_huge.ply', hdr + tri_pos + struct.pack('<I', 0xFFFFFFF0) + struct.pack('<3i', 0, 1, 2))
w('ply_inf.ply', 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n'
  'property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\ninf 0 0\n0 1 0\n3 0 1 2\n')
w('stl_ascii_nan.stl', 'solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex nan 0 0\nvertex 0 1 0\n'
  'endloop\nendfacet\nendsolid t\n')
w('stl_ascii_truncated.stl', 'solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0')

# Skeletons: autorig JSON.
def joint(name, parent, pos=(0, 0, 0)):
    return {"name": name, "parent": parent, "position": list(pos)}
def skel(joints):
    return json.dumps({"name": "bad", "space": "mesh", "joints": joints}, indent=1)
w('skel_cycle.json', skel([joint("a", "c"), joint("b", "a", (0, 1, 0)), joint("c", "b", (0, 2, 0))]))
w('skel_unknown_parent.json', skel([joint("root", None), joint("arm", "nobody", (0, 1, 0))]))
w('skel_duplicate_names.json', skel([joint("root", None), joint("arm", "root", (0, 1, 0)), joint("arm", "root", (1, 1, 0))]))
w('skel_not_numbers.json', skel([joint("root", None), {"name": "arm", "parent": "root", "position": ["x", 1, 2]}]))
w('skel_two_roots.json', skel([joint("root", None), joint("other", None, (0, 1, 0))]))
w('skel_index_parent_oob.json', skel([joint("root", None), joint("arm", 2147483647, (0, 1, 0))]))
w('skel_truncated.json', skel([joint("root", None), joint("arm", "root", (0, 1, 0))])[:60])
w('skel_deep_json.json', '{"name": "x", "space": "mesh", "joints": ' + '[' * n + ']' * n + '}')
# Skeletons: Pinocchio text (original format: name x y z parent-index).
w('skel_cycle.txt', 'a 0 0 0 -1\nb 0 1 0 c\nc 0 2 0 b\n')
w('skel_unknown_parent.txt', 'root 0 0 0 -1\narm 0 1 0 nobody\n')
w('skel_duplicate_names.txt', 'root 0 0 0 -1\narm 0 1 0 root\narm 1 1 0 root\n')
w('skel_not_numbers.txt', 'root 0 0 0 -1\narm 0 one 0 root\n')
w('skel_nan.txt', 'root 0 0 0 -1\narm 0 nan 0 root\n')
# Extended format with every joint's parent on a later line: resolving parents must not be cubic.
m = 20000
w('skel_reversed_chain.txt', ''.join('j%d 0 0 1 j%d\n' % (i, i + 1) for i in range(m)) + 'j%d 0 0 0\n' % m)

# Motions.
bvh_head = ('HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n'
            ' JOINT Spine\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n'
            '  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n}\n')
w('bvh_wrong_column_count.bvh', bvh_head + 'MOTION\nFrames: 2\nFrame Time: 0.033333\n' +
  '0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0\n')
w('bvh_bad_channel_count.bvh', bvh_head.replace('CHANNELS 3', 'CHANNELS 99') +
  'MOTION\nFrames: 1\nFrame Time: 0.033333\n0 0 0 0 0 0 0 0 0\n')
w('bvh_unknown_channel.bvh', bvh_head.replace('Zrotation Xrotation Yrotation\n  End', 'Zrotation Xrotation Wrotation\n  End') +
  'MOTION\nFrames: 1\nFrame Time: 0.033333\n0 0 0 0 0 0 0 0 0\n')
w('bvh_not_numbers.bvh', bvh_head + 'MOTION\nFrames: 1\nFrame Time: 0.033333\n0 0 0 0 zero 0 0 0 0\n')
w('bvh_nan.bvh', bvh_head + 'MOTION\nFrames: 1\nFrame Time: 0.033333\n0 0 0 0 nan 0 0 0 0\n')
w('bvh_frames_mismatch.bvh', bvh_head + 'MOTION\nFrames: 1000000000\nFrame Time: 0.033333\n0 0 0 0 0 0 0 0 0\n')
w('bvh_truncated.bvh', bvh_head[:120])
w('bvh_bad_frame_time.bvh', bvh_head + 'MOTION\nFrames: 1\nFrame Time: -1\n0 0 0 0 0 0 0 0 0\n')
k = 30000
w('bvh_deep_hierarchy.bvh', 'HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n' +
  ''.join('JOINT j%d { OFFSET 0 1 0 CHANNELS 1 Zrotation\n' % i for i in range(1, k)) +
  '}' * k + '\nMOTION\nFrames: 1\nFrame Time: 0.033333\n' + ' '.join(['0'] * k) + '\n')
frame = ' '.join(['0'] * 114)
w('motion_wrong_columns.txt', frame + '\n' + ' '.join(['0'] * 113) + '\n')
w('motion_not_numbers.txt', frame + '\n' + frame.replace('0', 'x', 1) + '\n')
w('motion_nan.txt', frame + '\n' + 'nan ' + ' '.join(['0'] * 113) + '\n')
w('motion_no_frames.txt', '# nothing but a comment\n\n')
ply_tri = b'ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n'
w('ply_negative_list_count.ply', ply_tri + b'element face 1\nproperty list int int vertex_indices\nend_header\n' +
  struct.pack('<9f', 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack('<i', -3) + struct.pack('<3i', 0, 1, 2))
w('ply_list_double_indices.ply', b'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n'
  b'property float z\nelement face 1\nproperty list int double vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n')
w('ply_list_count_past_end.ply', ply_tri + b'element face 1\nproperty list uint int vertex_indices\nend_header\n' +
  struct.pack('<9f', 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack('<I', 400000000) + struct.pack('<3i', 0, 1, 2))
w('obj_coordinate_past_float.obj', 'v 0 0 0\nv 1e39 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n')
w('gltf_scale_1e38.gltf', gltf(nodes=[{"mesh": 0, "scale": [1e38, 1e38, 1e38]}]))
w('bvh_frame_time_denormal.bvh', bvh_head + 'MOTION\nFrames: 1\nFrame Time: 1e-320\n0 0 0 0 0 0 0 0 0\n')
w('bvh_angle_huge.bvh', bvh_head + 'MOTION\nFrames: 1\nFrame Time: 0.033333\n0 0 0 0 1e308 0 0 0 0\n')
w('skel_joint_far.json', json.dumps({"name": "far", "space": "mesh", "joints": [
    {"name": "hips", "parent": None, "position": [0, 1, 0]},
    {"name": "head", "parent": "hips", "position": [0, 1e308, 0]}]}))
w('penalty_weight_huge.json', json.dumps({"format": "autorig-penalty-weights", "version": 1,
    "weights": [1e308, 0.23, 0.07, 0.46, 0.14, 0.12, 0.72, 0.05, 0.33]}))
