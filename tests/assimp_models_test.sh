#!/usr/bin/env bash
# Debian's assimp-testmodels through SensorCL and through Assimp alone (ctest: assimp_models,
# label "assets").
#
#   tests/assimp_models_test.sh BIN_DIR SOURCE_DIR OUT_DIR
#
# Downloads the package (apt-get download, no root needed) into a temporary folder and
# unpacks it there; where it cannot be had, the installed /usr/share/assimp/models is used,
# and without either the test is skipped (exit 77). Every model in OBJ, PLY, STL, OFF,
# glTF 2.0 (.gltf, .glb), COLLADA (.dae), FBX and 3DS goes through BIN_DIR/asset_compare,
# which prints the triangle counts of both and the rays cast against SensorCL's import
# and the brute-force reference. OUT_DIR/table.md and OUT_DIR/table.tsv get every model.
#
# A model passes when Assimp cannot read it, when neither finds a triangle, or when SensorCL
# has Assimp's triangle count, its bounding box within 1e-5 of the size and no ray mismatch.
# Every other model must be listed, with the reason, in tests/assimp_models_expected.tsv; an
# entry for a model that passes is an error too, so the list stays true.
set -uo pipefail
[ $# -eq 3 ] || { echo "usage: $0 BIN_DIR SOURCE_DIR OUT_DIR" >&2; exit 2; }
mkdir -p "$3"
bin=$(cd "$1" && pwd) src=$(cd "$2" && pwd) out=$(cd "$3" && pwd)
expected=$src/tests/assimp_models_expected.tsv
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

models=""
if (cd "$tmp" && apt-get download -qq assimp-testmodels >/dev/null 2>&1) && dpkg-deb -x "$tmp"/assimp-testmodels_*.deb "$tmp/pkg"; then
  models=$tmp/pkg/usr/share/assimp/models
  echo "assimp-testmodels: downloaded $(basename "$tmp"/assimp-testmodels_*.deb)"
elif [ -d /usr/share/assimp/models ]; then
  models=/usr/share/assimp/models
  echo "assimp-testmodels: download failed, using the installed $models"
else
  echo "assimp-testmodels: cannot be downloaded (apt-get download) nor found installed: skipped"
  exit 77
fi

cd "$models"
find . -type f \( -iname '*.obj' -o -iname '*.ply' -o -iname '*.stl' -o -iname '*.off' -o -iname '*.gltf' \
  -o -iname '*.glb' -o -iname '*.dae' -o -iname '*.fbx' -o -iname '*.3ds' \) | sed 's#^\./##' | LC_ALL=C sort >"$tmp/list"

printf 'model\tassimp\tsensorcl\tbox\tmeshes\tinstances\trays\thits\tmismatches\tgrazing\tverdict\tnote\n' >"$out/table.tsv"
failures=0 passed=0 explained=0 unreadable=0
while IFS= read -r model; do
  line=$(timeout 300 "$bin/asset_compare" --label "$model" "$model" 2>"$tmp/err")
  rc=$?
  if [ $rc -ne 0 ] || [ -z "$line" ]; then
    line=$(printf '%s\t-\terror\t-\t-\t-\t-\t-\t-\t-\tasset_compare exited %d: %s' "$model" "$rc" "$(head -c 300 "$tmp/err" | tr '\t\n' '  ')")
  fi
  IFS=$'\t' read -r _ assimp ours box _ _ _ _ mismatches _ note <<<"$line"
  reason=$(awk -F'\t' -v m="$model" '$1 == m { print $2 }' "$expected" 2>/dev/null)
  if [ "$assimp" = error ]; then
    verdict="Assimp cannot read it"
    unreadable=$((unreadable + 1))
  elif [ "$assimp" = 0 ] && [ "$ours" = error ] && [ $rc -eq 0 ]; then
    verdict="no triangles in either"
  elif [ "$assimp" = "$ours" ] && [ "$mismatches" = 0 ] && awk -v b="$box" 'BEGIN { exit !(b + 0 <= 1e-5) }'; then
    verdict=same
  elif [ -n "$reason" ]; then
    verdict="differs, expected: $reason"
    explained=$((explained + 1))
  else
    verdict="DIFFERS (not in tests/assimp_models_expected.tsv)"
    failures=$((failures + 1))
    echo "FAIL $line"
  fi
  case $verdict in same | "no triangles in either" | "Assimp cannot read it")
    passed=$((passed + 1))
    if [ -n "$reason" ]; then
      verdict="$verdict; STALE entry in tests/assimp_models_expected.tsv"
      failures=$((failures + 1))
      echo "FAIL $model: listed as differing ($reason) but it does not"
    fi ;;
  esac
  # The line's fields, then the verdict before the note.
  printf '%s\t%s\t%s\n' "$(cut -f1-10 <<<"$line")" "$verdict" "$note" >>"$out/table.tsv"
done <"$tmp/list"

{
  echo "# assimp-testmodels through SensorCL and Assimp"
  echo
  echo "Written by tests/assimp_models_test.sh. Triangles over instances, after triangulation; box:"
  echo "how far the boxes of SensorCL's placed instances and of Assimp's node-transformed meshes differ, over their size."
  echo "Rays: cast by the OpenCL caster and by the brute-force reference; grazing ones hit within"
  echo "the float bound of a triangle's border."
  echo
  echo "| model | Assimp | SensorCL | box | meshes | instances | rays | hits | mismatches | grazing | verdict | note |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|"
  tail -n +2 "$out/table.tsv" | sed 's/|/\\|/g; s/\t/ | /g; s/^/| /; s/$/ |/'
} >"$out/table.md"

total=$(wc -l <"$tmp/list")
echo "assimp-testmodels: $total models; $passed pass, $explained differ for a listed reason ($unreadable Assimp cannot read); $failures failures"
echo "table: $out/table.md"
[ "$failures" -eq 0 ]
