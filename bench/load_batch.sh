#!/usr/bin/env bash
# Load test: `autorig batch DIR -o OUT -j2` over 20, 100 and 200 meshes (copies of the
# small shared characters, each with a sidecar giving its joints, so every file runs
# the weights-only pipeline: load, repair, heat weights, glTF write). Prints the peak
# resident memory (GNU time's "Maximum resident set size") and wall time of each run:
# the peak must not grow with the number of files.
# Usage: bench/load_batch.sh [path/to/autorig]   (default build/autorig)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cli="${1:-$here/build/autorig}"
[ -x /usr/bin/time ] || { echo "needs GNU time (apt-get install time)" >&2; exit 1; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# Mesh-space skeletons from the characters' reference joints (parent indices -> names).
python3 - "$here/../shared/data/characters" "$work" <<'PY'
import json, sys
src, dst = sys.argv[1], sys.argv[2]
for name in ["cesiumman", "fox", "riggedfigure"]:
    j = json.load(open(f"{src}/{name}.joints.json"))["joints"]
    out = {"name": name, "space": "mesh", "joints": [
        {"name": x["name"], "parent": (j[x["parent"]]["name"] if x["parent"] >= 0 else None),
         "position": x["position"]} for x in j]}
    json.dump(out, open(f"{dst}/{name}.skel.json", "w"))
PY

printf "%-6s %-14s %-10s %s\n" files peak_rss_MiB wall_s exit
for n in 20 100 200; do
    in="$work/in$n"; out="$work/out$n"
    mkdir -p "$in"
    chars=(cesiumman fox riggedfigure)
    for ((i = 0; i < n; ++i)); do
        c="${chars[$((i % 3))]}"
        cp "$here/../shared/data/characters/$c.obj" "$in/m$(printf %03d $i).obj"
        printf '{"joints": "%s"}\n' "$work/$c.skel.json" > "$in/m$(printf %03d $i).rig.json"
    done
    set +e
    /usr/bin/time -v -o "$work/time$n.txt" "$cli" batch "$in" -o "$out" -j2 -q > "$work/log$n.txt" 2>&1
    code=$?
    set -e
    rss_kb=$(awk -F: '/Maximum resident set size/ {gsub(/ /, "", $2); print $2}' "$work/time$n.txt")
    wall=$(awk '/Elapsed \(wall clock\)/ {print $NF}' "$work/time$n.txt")
    made=$(find "$out" -name '*.glb' | wc -l)
    printf "%-6s %-14s %-10s %s (%s .glb written)\n" "$n" "$((rss_kb / 1024))" "$wall" "$code" "$made"
done
