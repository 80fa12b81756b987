#!/bin/bash
# Builds a real evaluation protocol for `innermouth eval` (docs/quality.md)
# from photos Debian ships, written by no one on this project:
#
#   people:     /usr/share/doc/libdlib19.1/examples/johns/<name>/*.jpg
#               (package libdlib19.1: 150x150 face crops of five people,
#               public domain per the package); every photo is a target
#               except the person's teeth photo: the first in name order
#               whose teeth `innermouth teeth` finds at the protocol's
#               upscale (3x: 450x450); copies of it (same bytes) are left
#               out too. Targets with a shut mouth are skipped
#               by eval itself (and listed).
#   other teeth: the next person's teeth photo (in name order, cyclic).
#   mouth db:   `innermouth example`'s database, cut from dlib's
#               hand-labelled faces in examples/faces/ (PASCAL VOC photos of
#               other people; each entry's subject names its photo), so it
#               holds no image of any John, which eval checks by subject.
#   tongue db, wall: the synthetic speaker's (`innermouth make-dataset`):
#               Debian ships no real tongue images. With no timing for the
#               photos, the full method draws no tongue (docs/quality.md).
#
# Usage: tools/eval/make-protocol.sh --out DIR [--innermouth BIN]
#          [--dataset DIR] [--mouth-db DIR] [--people N]
#   --dataset   an existing synthetic speaker (its tongue-db/ and wall.png);
#               default: made in DIR/dataset (one mouth image, to be quick)
#   --mouth-db  an existing `innermouth example` database; default: made in
#               DIR/example/mouth-db
#   --people N  only the first N people (a small part, for the tests)
# Deterministic: the same packages give the same protocol.
set -euo pipefail

out="" im="build/innermouth" dataset="" mouthdb="" people=0
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2 ;;
    --innermouth) im=$2; shift 2 ;;
    --dataset) dataset=$2; shift 2 ;;
    --mouth-db) mouthdb=$2; shift 2 ;;
    --people) people=$2; shift 2 ;;
    -h|--help) sed -n '2,32p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "make-protocol: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
[ -n "$out" ] || { echo "make-protocol: --out DIR is required" >&2; exit 2; }
johns=/usr/share/doc/libdlib19.1/examples/johns
[ -d "$johns" ] || { echo "make-protocol: $johns: missing (Debian package libdlib19.1)" >&2; exit 1; }
command -v oiiotool >/dev/null || { echo "make-protocol: oiiotool missing (Debian package openimageio-tools)" >&2; exit 1; }
[ -x "$im" ] || { echo "make-protocol: $im: not an executable (build first, or give --innermouth)" >&2; exit 1; }
mkdir -p "$out"
out=$(cd "$out" && pwd)

if [ -z "$dataset" ]; then
  dataset=$out/dataset
  [ -f "$dataset/wall.png" ] || "$im" make-dataset --out "$dataset" --mouth-images 1 --subjects 1 --force -q
fi
if [ -z "$mouthdb" ]; then
  mouthdb=$out/example/mouth-db
  [ -f "$mouthdb/manifest.json" ] || "$im" example --out "$out/example" >/dev/null
fi
dataset=$(cd "$dataset" && pwd)
mouthdb=$(cd "$mouthdb" && pwd)

# The teeth photo of each person: the first whose teeth are found at 3x.
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
names=()
teeth=()
for d in "$johns"/*/; do
  name=$(basename "$d")
  pick=""
  for f in $(ls "$d" | sort); do
    oiiotool "$d/$f" --resize 450x450 -o "$scratch/t.png"
    if "$im" teeth --image "$scratch/t.png" --out "$scratch/teeth" -q >/dev/null 2>&1; then pick=$d$f; rm -rf "$scratch/teeth"; break; fi
    rm -rf "$scratch/teeth"
  done
  [ -n "$pick" ] || { echo "make-protocol: $name: no photo with teeth found; left out" >&2; continue; }
  names+=("$name")
  teeth+=("$pick")
  [ "$people" -gt 0 ] && [ "${#names[@]}" -ge "$people" ] && break
done
n=${#names[@]}
[ "$n" -ge 2 ] || { echo "make-protocol: fewer than two people with teeth photos" >&2; exit 1; }

{
  echo '{'
  echo ' "format": "innermouth-eval-protocol",'
  echo ' "version": 1,'
  echo ' "made_by": "tools/eval/make-protocol.sh (docs/quality.md)",'
  echo " \"mouth_db\": \"$mouthdb\","
  echo " \"tongue_db\": \"$dataset/tongue-db\","
  echo " \"wall\": \"$dataset/wall.png\","
  echo ' "upscale": 3,'
  echo ' "people": ['
  for ((i = 0; i < n; i++)); do
    other=${teeth[$(((i + 1) % n))]}
    echo "  {\"name\": \"${names[$i]}\", \"subject\": \"${names[$i]}\","
    echo "   \"teeth\": \"${teeth[$i]}\","
    echo "   \"other_teeth\": \"$other\","
    echo '   "targets": ['
    first=1
    for f in $(ls "$johns/${names[$i]}" | sort); do
      p=$johns/${names[$i]}/$f
      cmp -s "$p" "${teeth[$i]}" && continue  # the teeth photo itself, or a copy of it (John_Shimkus has one)
      [ $first -eq 1 ] || echo ','
      printf '    {"image": "%s"}' "$p"
      first=0
    done
    echo ''
    echo -n '   ]}'
    [ $i -lt $((n - 1)) ] && echo ',' || echo ''
  done
  echo ' ]'
  echo '}'
} > "$out/protocol.json.tmp"
mv "$out/protocol.json.tmp" "$out/protocol.json"
echo "make-protocol: $out/protocol.json: $n people" >&2
