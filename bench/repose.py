#!/usr/bin/env python3
"""Rig quality in other poses: each character of ../shared/data/characters re-posed through its
artist's own skin (linear blend skinning with the artist's weights and joints), rigged from the
posed OBJ with `autorig rig` and scored with `autorig eval` against the posed artist joints.

The poses turn artist joints about their rest positions: arms lowered and raised (about the
forward axis), legs apart, elbows and knees bent, the head turned, and a mix. The character faces
+Z with +Y up in these files (their map notes say so); left and right come from the map.

Usage: bench/repose.py [BUILD_DIR] [OUT_DIR]   (OUT_DIR keeps the posed references, rigs, eval JSON)
Prints a Markdown table: per character and pose, mean joint error (of the posed mesh's height),
max, embedded ok, part agreement, and the rig's exit code when it fails.
"""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
UP, FWD = (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
# Per template, the limbs each pose turns: (root, next joint of its chain, toward).
# A quadruped's "arms" swing its front legs forward, its "elbows" bend the front knees
# back and its "knees" the hocks forward.
LIMBS = {
    "human": {"arms": [("UpperArm", "LowerArm", "down")], "elbows": [("LowerArm", "Hand", "forward")],
              "legs": [("UpperLeg", "LowerLeg", "outward")], "knees": [("LowerLeg", "Foot", "backward")]},
    "quadruped": {"arms": [("FrontUpperLeg", "FrontLowerLeg", "forward")],
                  "elbows": [("FrontLowerLeg", "FrontFoot", "backward")],
                  "legs": [("FrontUpperLeg", "FrontLowerLeg", "outward"), ("HindUpperLeg", "HindLowerLeg", "outward")],
                  "knees": [("HindLowerLeg", "HindFoot", "forward")]},
}


def sub(a, b): return tuple(x - y for x, y in zip(a, b))
def add(a, b): return tuple(x + y for x, y in zip(a, b))
def scale(a, s): return tuple(x * s for x in a)
def dot(a, b): return sum(x * y for x, y in zip(a, b))
def cross(a, b): return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
def norm(a): return math.sqrt(dot(a, a))
def unit(a): n = norm(a); return scale(a, 1.0 / n)
def matvec(M, v): return tuple(dot(r, v) for r in M)
def matmul(A, B): return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def rotation(axis, degrees):
    """Rodrigues: the rotation by `degrees` about unit `axis` (right-handed)."""
    x, y, z = unit(axis)
    t = math.radians(degrees)
    c, s, C = math.cos(t), math.sin(t), 1.0 - math.cos(t)
    return [[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
            [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C]]


def toward(direction, target):
    """Axis turning `direction` toward `target` by a positive angle."""
    return cross(direction, target)


class Reference:
    def __init__(self, path):
        self.path = path
        self.joints = json.load(open(path + ".joints.json"))
        self.weights = json.load(open(path + ".weights.json"))
        self.map = json.load(open(path + ".map.json"))
        self.names = [j["name"] for j in self.joints["joints"]]
        self.parent = [j["parent"] for j in self.joints["joints"]]
        self.pos = [tuple(j["position"]) for j in self.joints["joints"]]
        self.obj = open(path + ".obj").read().splitlines()

    def index(self, template_joint):
        artist = self.map["joints"].get(template_joint)
        return self.names.index(artist) if artist else None

    def child_direction(self, template_joint, next_template_joint):
        """Rest direction of the artist bone from template_joint toward the next joint of its chain."""
        j = self.index(template_joint)
        if j is None:
            return None
        k = self.index(next_template_joint) if next_template_joint else None
        if k is None:  # the chain's next joint is not mapped: the artist joint's first child
            kids = [c for c, p in enumerate(self.parent) if p == j]
            if not kids:
                return None
            k = kids[0]
        return unit(sub(self.pos[k], self.pos[j]))


def pose_rotations(ref, pose):
    """{artist joint index: 3x3 rotation about its rest position} for a named pose."""
    rot = {}

    def turn(template_joint, next_joint, target_of, degrees):
        j = ref.index(template_joint)
        d = ref.child_direction(template_joint, next_joint)
        if j is None or d is None:
            return
        axis = toward(d, target_of(d, template_joint))
        if norm(axis) < 1e-6:
            return
        rot[j] = matmul(rotation(axis, degrees), rot.get(j, [[1, 0, 0], [0, 1, 0], [0, 0, 1]]))

    down = lambda d, t: scale(UP, -1.0)
    forward = lambda d, t: FWD
    backward = lambda d, t: scale(FWD, -1.0)

    def outward(d, t):
        side = 1.0 if t.startswith("left") else -1.0
        return scale(ref_left, side)

    # Character-left from the artist joints the map calls left.
    leg_root = "UpperLeg" if ref.index("leftUpperLeg") is not None else "HindUpperLeg"
    la, ra = ref.index("left" + leg_root), ref.index("right" + leg_root)
    ref_left = unit(sub(ref.pos[la], ref.pos[ra]))
    targets = {"down": down, "forward": forward, "backward": backward, "outward": outward}

    def limbs(kind, degrees):
        for root, nxt, target in LIMBS[ref.map["template"]][kind]:
            for s in ("left", "right"):
                turn(s + root, s + nxt, targets[target], degrees)

    arms = lambda d: limbs("arms", d)
    elbows = lambda d: limbs("elbows", d)
    legs = lambda d: limbs("legs", d)
    knees = lambda d: limbs("knees", d)

    def head(degrees):
        j = ref.index("head")
        if j is not None:
            rot[j] = rotation(UP, degrees)

    if pose == "rest":
        pass
    elif pose.startswith("arms"):
        arms(float(pose[4:]))
    elif pose.startswith("elbows"):
        elbows(float(pose[6:]))
    elif pose.startswith("legs"):
        legs(float(pose[4:]))
    elif pose.startswith("knees"):
        knees(float(pose[5:]))
    elif pose.startswith("head"):
        head(float(pose[4:]))
    elif pose == "mixed":
        arms(15.0); elbows(25.0); legs(8.0); knees(15.0); head(20.0)
    else:
        raise SystemExit("unknown pose " + pose)
    return rot


def global_transforms(ref, rot):
    """Per artist joint (M, t): x -> M x + t, parents first (the file lists parents first)."""
    G = []
    I = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    for j, p in enumerate(ref.parent):
        R = rot.get(j, I)
        # local: x -> R (x - p_j) + p_j
        t_local = sub(ref.pos[j], matvec(R, ref.pos[j]))
        if p < 0:
            G.append((R, t_local))
        else:
            M, t = G[p]
            G.append((matmul(M, R), add(matvec(M, t_local), t)))
    return G


def strip_normal(corner):
    """An OBJ face corner v/vt/vn without its normal: v/vt or v."""
    parts = corner.split("/")
    return parts[0] + ("/" + parts[1] if len(parts) > 1 and parts[1] else "")


def write_posed(ref, pose, out_base):
    rot = pose_rotations(ref, pose)
    G = global_transforms(ref, rot)
    rows = ref.weights["vertices"]
    vi = 0
    lines = []
    for line in ref.obj:
        if line.startswith("v "):
            v = tuple(float(x) for x in line.split()[1:4])
            acc, wsum = (0.0, 0.0, 0.0), 0.0
            for j, w in rows[vi]:
                M, t = G[j]
                acc = add(acc, scale(add(matvec(M, v), t), w))
                wsum += w
            p = scale(acc, 1.0 / wsum) if wsum > 0 else v
            lines.append("v %.9g %.9g %.9g" % p)
            vi += 1
        elif line.startswith("vn "):
            continue  # rest normals are wrong once posed
        elif line.startswith("f "):
            lines.append("f " + " ".join(strip_normal(c) for c in line.split()[1:]))
        else:
            lines.append(line)
    assert vi == len(rows), "weights do not match the OBJ's vertices"
    open(out_base + ".obj", "w").write("\n".join(lines) + "\n")
    joints = json.loads(json.dumps(ref.joints))
    for j, e in enumerate(joints["joints"]):
        M, t = G[j]
        e["position"] = list(add(matvec(M, ref.pos[j]), t))
        e.pop("bind_matrix", None)
    json.dump(joints, open(out_base + ".joints.json", "w"))
    for ext in (".weights.json", ".map.json"):
        shutil.copyfile(ref.path + ext, out_base + ext)


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "build")
    cli = os.path.join(build, "autorig")
    if not os.access(cli, os.X_OK):
        raise SystemExit("no %s (build the autorig_cli target first)" % cli)
    work = sys.argv[2] if len(sys.argv) > 2 else tempfile.mkdtemp()
    os.makedirs(work, exist_ok=True)
    poses = os.environ.get("POSES", "rest arms20 arms-20 arms40 elbows30 elbows60 legs10 knees25 head30 mixed").split()
    names = os.environ.get("CHARACTERS", "cesiumman brainstem riggedfigure fox").split()
    print("| character | pose | mean | max (joint) | embedded | agreement | rig |")
    print("|---|---|---:|---|---|---:|---|")
    for name in names:
        ref = Reference(os.path.join(HERE, "..", "shared", "data", "characters", name))
        template = ref.map["template"]
        for pose in poses:
            d = os.path.join(work, name + "_" + pose)
            os.makedirs(d, exist_ok=True)
            base = os.path.join(d, name)
            write_posed(ref, pose, base)
            rig = base + ".rig.glb"
            r = subprocess.run([cli, "rig", base + ".obj", "-o", rig, "-s", template, "-q"],
                               capture_output=True, text=True)
            if r.returncode != 0:
                print("| %s | %s | - | - | - | - | exit %d: %s |" % (name, pose, r.returncode, r.stderr.strip().splitlines()[-1:]))
                continue
            e = subprocess.run([cli, "eval", rig, "--reference", base, "--json"], capture_output=True, text=True)
            if e.returncode != 0:
                print("| %s | %s | - | - | - | - | eval exit %d: %s |" % (name, pose, e.returncode, e.stderr.strip()))
                continue
            j = json.loads(e.stdout)
            je = j["joint_error"]
            print("| %s | %s | %.4f | %.4f (%s) | %s | %.1f%% | ok |" % (
                name, pose, je["mean"], je["max"], je["max_joint"], "yes" if j["embedded_ok"] else "no",
                100 * j["part_agreement"]))
            sys.stdout.flush()


if __name__ == "__main__":
    main()
