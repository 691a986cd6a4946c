#!/usr/bin/env bash
# Rig quality against the artists' rigs, over every shared character
# (../shared/data/characters beside the checkout): each is rigged from its raw NAME.obj and
# from its original file NAME.orig.* with default options except --skeleton (the template
# NAME.map.json is written for) and, unless ORIENT=auto, --up/--forward from manifest.json;
# then scored with `autorig eval`. Prints one Markdown row per input, then per part of
# bench/quality-split.txt and in total: inputs embedded ok, mean of the mean and of the max
# joint errors (/ height), mean part agreement. An original the reader cannot read yet is
# listed as not read. Each rig's review (docs/review.md) is shown beside its score, and a last
# table counts the rigs flagged for review among those embedded ok and those not.
# TEMPLATE=detect leaves the template to `--skeleton detect` (the default) instead.
# Usage: [ORIENT=auto] [TEMPLATE=detect] bench/quality.sh [BUILD_DIR] [OUT_DIR]   (OUT_DIR keeps rigs and eval JSON)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
cli="$build/autorig"
[ -x "$cli" ] || { echo "no $cli (build the autorig_cli target first)" >&2; exit 2; }
if [ -n "${2:-}" ]; then work="$2"; mkdir -p "$work"; else work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT; fi
data="$here/../shared/data/characters"
[ -d "$data" ] || { echo "no $data (the shared characters live beside the checkout)" >&2; exit 2; }
exec python3 - "$cli" "$data" "$work" "$here/bench/quality-split.txt" "${ORIENT:-given}" "${TEMPLATE:-map}" <<'PY'
import glob, json, os, subprocess, sys, time
cli, data, work, split_file, orient, template_mode = sys.argv[1:7]
split = {}
for line in open(split_file):
    line = line.split("#")[0].split()
    if len(line) == 2: split[line[1]] = line[0]
items = json.load(open(os.path.join(data, "manifest.json")))["items"]
def turn(axis, file_up):
    # The reader turns a file's stated up axis to +Y (assimp_import.h); the manifest's axes are
    # the file's own, so they turn with it: the same least rotations as up_to_y there.
    rot = {"+z": lambda x, y, z: (x, z, -y), "-z": lambda x, y, z: (x, -z, y), "+x": lambda x, y, z: (y, -x, z),
           "-x": lambda x, y, z: (-y, x, z), "-y": lambda x, y, z: (x, -y, -z)}.get(file_up.lower())
    a = axis.lower().lstrip("+")
    sign = -1 if a.startswith("-") else 1
    v = [0, 0, 0]
    v["xyz".index(a[-1])] = sign
    if rot: v = list(rot(*v))
    k = [i for i in range(3) if v[i]][0]
    return ("+" if v[k] > 0 else "-") + "xyz"[k]
def given_axes(inp, item):
    if inp.endswith(".obj"): return [item["up"], "--forward", item["forward"]]
    info = json.loads(subprocess.run([cli, "info", inp, "--json", "-q"], capture_output=True, text=True).stdout or "{}")
    up = info.get("file_up") or "+y"
    return [turn(item["up"], up), "--forward", turn(item["forward"], up)]
rows = []
print("| character | part | input | rig s | embedded | mean | max (joint) | agreement | review |")
print("|---|---|---|---:|---|---:|---|---:|---|")
for name in sorted(items, key=lambda n: (split.get(n, "~"), n)):
    item = items[name]
    template = json.load(open(os.path.join(data, name + ".map.json")))["template"]
    inputs = [os.path.join(data, name + ".obj")] + sorted(glob.glob(os.path.join(data, name + ".orig.*")))
    for inp in inputs:
        base = os.path.basename(inp)
        rig = os.path.join(work, base + ".rig.glb")
        args = [cli, "rig", inp, "-o", rig, "--json"]
        if template_mode != "detect": args += ["--skeleton", template]
        if orient == "given": args += ["--up", *given_axes(inp, item)]
        t0 = time.monotonic()
        r = subprocess.run(args, capture_output=True, text=True)
        secs = time.monotonic() - t0
        part = split.get(name, "-")
        if r.returncode != 0:
            err = (r.stderr.strip().splitlines() or ["?"])[-1]
            what = "not read" if r.returncode == 2 and inp != inputs[0] else "rig failed"
            print("| %s | %s | %s | - | %s (exit %d): %s | | | | |" % (name, part, base, what, r.returncode, err[:90]))
            if what == "rig failed": rows.append((part, base, False, None, None, None, True, ""))
            continue
        rj = json.loads(r.stdout)
        review = rj["review"]
        used = (rj.get("template") or {}).get("name", "")
        codes = ", ".join(k["code"] for k in review["reasons"])
        rtext = ("**review** %.2f: %s" % (review["score"], codes)) if review["needed"] else (
            "%.2f%s" % (review["score"], (": " + codes) if codes else ""))
        if used != template: rtext += " (template %s)" % used
        e = subprocess.run([cli, "eval", rig, "--reference", os.path.join(data, name), "--json"],
                           capture_output=True, text=True)
        if e.returncode != 0:
            print("| %s | %s | %s | %.1f | eval failed: %s | | | | |" % (name, part, base, secs, e.stderr.strip()[:90]))
            continue
        open(os.path.join(work, base + ".eval.json"), "w").write(e.stdout)
        j = json.loads(e.stdout)
        je = j["joint_error"]
        ok = bool(j["embedded_ok"])
        print("| %s | %s | %s | %.1f | %s | %.4f | %.4f (%s) | %.1f%% | %s |" % (
            name, part, base, secs, "yes" if ok else "no", je["mean"], je["max"], je["max_joint"],
            100 * j["part_agreement"], rtext))
        rows.append((part, base, ok, je["mean"], je["max"], j["part_agreement"], review["needed"], used))
print()
print("| part | inputs | embedded ok | mean joint error | mean max error | mean agreement |")
print("|---|---:|---:|---:|---:|---:|")
for part in ["train", "validation", "all"]:
    for kind, pick in [("OBJ", lambda b: b.endswith(".obj")), ("original", lambda b: ".orig." in b)]:
        sel = [r for r in rows if (part == "all" or r[0] == part) and pick(r[1])]
        if not sel: continue
        scored = [r for r in sel if r[3] is not None]
        mean = lambda k: sum(r[k] for r in scored) / len(scored) if scored else float("nan")
        print("| %s, %s | %d | %d | %.4f | %.4f | %.1f%% |" % (part, kind, len(sel), sum(1 for r in sel if r[2]),
                                                         mean(3), mean(4), 100 * mean(5)))
print()
print("| part | inputs | not embedded ok: flagged | embedded ok: flagged |")
print("|---|---:|---:|---:|")
for part in ["train", "validation", "all"]:
    for kind, pick in [("OBJ", lambda b: b.endswith(".obj")), ("original", lambda b: ".orig." in b)]:
        sel = [r for r in rows if (part == "all" or r[0] == part) and pick(r[1])]
        if not sel: continue
        bad = [r for r in sel if not r[2]]
        good = [r for r in sel if r[2]]
        pct = lambda a, b: "%d/%d (%.0f%%)" % (a, b, 100.0 * a / b) if b else "0/0"
        print("| %s, %s | %d | %s | %s |" % (part, kind, len(sel), pct(sum(1 for r in bad if r[6]), len(bad)),
                                            pct(sum(1 for r in good if r[6]), len(good))))
PY
