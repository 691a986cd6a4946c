#!/usr/bin/env bash
# Rig quality against the artists' rigs: rigs every shared character from its raw file
# (../shared/data/characters/NAME.obj beside the checkout, and NAME.orig.glb when present)
# and prints `autorig eval` metrics as a Markdown table.
# The only option given to `autorig rig` is --skeleton, the template NAME.map.json is
# written for (human or quadruped); everything else is the default.
# Usage: bench/quality.sh [BUILD_DIR] [OUT_DIR]   (OUT_DIR keeps the rigs and eval JSON)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
cli="$build/autorig"
[ -x "$cli" ] || { echo "no $cli (build the autorig_cli target first)" >&2; exit 2; }
if [ -n "${2:-}" ]; then work="$2"; mkdir -p "$work"; else work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT; fi
data="$here/../shared/data/characters"
[ -d "$data" ] || { echo "no $data (the shared characters live beside the checkout)" >&2; exit 2; }

# Targets (issue #8): mean joint error <= 0.04 of height; part agreement per character.
declare -A agree_target=([cesiumman]=0.80 [brainstem]=0.80 [riggedfigure]=0.65 [fox]=0.70)

field() { python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

printf '| character | input | rig s | mean | median | max (joint) | embedded | agreement | L1 | CD-J2J | CD-J2B | CD-B2B | zero-w | infl | targets |\n'
printf '|---|---|---:|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---|\n'
for name in cesiumman brainstem riggedfigure fox; do
  template="$(field "$data/$name.map.json" 'j["template"]')"
  inputs=("$data/$name.obj")
  if [ -f "$data/$name.orig.glb" ]; then inputs+=("$data/$name.orig.glb"); fi
  for input in "${inputs[@]}"; do
    base="$(basename "$input")"
    rig="$work/$base.rig.glb"
    start=$(date +%s.%N)
    if ! "$cli" rig "$input" -o "$rig" --skeleton "$template" -q 2>"$work/$base.rig.err"; then
      printf '| %s | %s | - | rig failed: %s |\n' "$name" "$base" "$(tail -1 "$work/$base.rig.err")"
      continue
    fi
    secs=$(echo "$(date +%s.%N) - $start" | bc -l)
    js="$work/$base.eval.json"
    if ! "$cli" eval "$rig" --reference "$data/$name" --json >"$js" 2>"$work/$base.eval.err"; then
      printf '| %s | %s | %.1f | eval failed: %s |\n' "$name" "$base" "$secs" "$(tail -1 "$work/$base.eval.err")"
      continue
    fi
    python3 - "$js" "$name" "$base" "$secs" "${agree_target[$name]}" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
name, base, secs, target = sys.argv[2], sys.argv[3], float(sys.argv[4]), float(sys.argv[5])
e = j["joint_error"]
verdict = ("joints ok" if e["mean"] <= 0.04 else "joints MISSED") + ", " + \
          ("parts ok" if j["part_agreement"] >= target else "parts MISSED (%.0f%%)" % (100 * target))
print("| %s | %s | %.1f | %.4f | %.4f | %.4f (%s) | %s | %.1f%% | %.3f | %.4f | %.4f | %.4f | %d | %d | %s |" % (
    name, base, secs, e["mean"], e["median"], e["max"], e["max_joint"], "yes" if j["embedded_ok"] else "no",
    100 * j["part_agreement"], j["part_l1"], j["cd_j2j"], j["cd_j2b"], j["cd_b2b"], j["zero_weight_vertices"],
    j["max_influences"], verdict))
PY
  done
done
