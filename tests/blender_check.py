# Blender check of rigged glTF files written by autorig: Blender's own glTF importer
# must give an armature with one bone per skin joint and a mesh with one vertex group
# per joint (same names), bound to that armature, whose evaluated (skinned) vertices
# at the bind pose match the rest positions, and which moves when a bone turns.
#
#   blender -b --factory-startup --python tests/blender_check.py -- FILE.glb [FILE.glb ...]
#
# Exit status 0 when every file passes, 1 otherwise. ctest runs it only when a
# `blender` executable is found (tests/js/CMakeLists.txt); Blender is not a
# dependency of the build.
import json
import struct
import sys

import bpy  # noqa: E402  (only inside Blender)
from mathutils import Quaternion, Vector


def skin_joint_names(path):
    """Joint names of the first skin, read from the file itself."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] == b"glTF":
        (json_len,) = struct.unpack_from("<I", data, 12)
        doc = json.loads(data[20:20 + json_len].decode("utf-8"))
    else:
        doc = json.loads(data.decode("utf-8"))
    skin = doc["skins"][0]
    return [doc["nodes"][n].get("name", "node%d" % n) for n in skin["joints"]]


def check(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=path)
    names = skin_joint_names(path)
    arms = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
    meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
    if len(arms) != 1:
        return "expected one armature, found %d" % len(arms)
    arm = arms[0]
    bones = [b.name for b in arm.data.bones]
    if sorted(bones) != sorted(names):
        return "armature bones %s differ from skin joints %s" % (sorted(bones), sorted(names))
    if not meshes:
        return "no mesh object"
    for m in meshes:
        groups = sorted(g.name for g in m.vertex_groups)
        if groups != sorted(names):
            return "mesh %s: vertex groups %s differ from joints %s" % (m.name, groups, sorted(names))
        mods = [mod for mod in m.modifiers if mod.type == "ARMATURE"]
        if len(mods) != 1 or mods[0].object != arm:
            return "mesh %s is not bound to the armature" % m.name

    # Bind pose: evaluated vertices equal the rest vertices.
    mesh = meshes[0]
    rest = [mesh.matrix_world @ v.co for v in mesh.data.vertices]
    lo = Vector([min(p[i] for p in rest) for i in range(3)])
    hi = Vector([max(p[i] for p in rest) for i in range(3)])
    size = (hi - lo).length

    def evaluated():
        depsgraph = bpy.context.evaluated_depsgraph_get()
        ev = mesh.evaluated_get(depsgraph)
        return [mesh.matrix_world @ v.co for v in ev.data.vertices]

    posed = evaluated()
    worst = max((a - b).length for a, b in zip(posed, rest))
    if worst > 1e-4 * size:
        return "bind pose moves vertices by %g (size %g)" % (worst, size)

    # Turning the first weighted bone below the root moves some vertices.
    pb = None
    for b in arm.pose.bones:
        if b.parent is not None and mesh.vertex_groups.get(b.name) is not None:
            group = mesh.vertex_groups[b.name].index
            if any(g.group == group and g.weight > 0 for v in mesh.data.vertices for g in v.groups):
                pb = b
                break
    if pb is not None:
        pb.rotation_mode = "QUATERNION"
        pb.rotation_quaternion = Quaternion((1, 0, 0), 0.7)
        bpy.context.view_layer.update()
        moved = evaluated()
        if max((a - b).length for a, b in zip(moved, rest)) < 1e-3 * size:
            return "turning bone %s moves nothing" % pb.name
        pb.rotation_quaternion = Quaternion()
    return None


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if not argv:
        print("usage: blender -b --python blender_check.py -- FILE.glb ...")
        sys.exit(2)
    failed = False
    for path in argv:
        try:
            err = check(path)
        except Exception as e:  # report and go on with the next file
            err = "%s: %s" % (type(e).__name__, e)
        print("%s: %s" % (path, "ok" if err is None else err))
        failed = failed or err is not None
    sys.exit(1 if failed else 0)


main()
