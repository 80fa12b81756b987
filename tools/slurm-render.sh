#!/usr/bin/env bash
# Renders on a Slurm farm: a job array, one task per chunk of frames, each
# running `innermouth render RENDER_ARGS --frames A-B --out OUT -q` into the
# one shared OUT, then a job that waits for the whole array to succeed
# (--dependency=afterok) and runs `innermouth encode --frames OUT/frames`.
#
# Usage: tools/slurm-render.sh --frames A-B | --count N  --out DIR  [options] -- RENDER_ARGS...
#
#   --frames A-B        frames to render (inclusive)
#   --count N           frames 0..N-1 (instead of --frames)
#   --chunk K           frames per task (default 8)
#   --tasks T           instead: the range split into at most T equal chunks
#   --out DIR           shared output directory, seen at the same path by every node
#   --video FILE        the MP4 to encode (default OUT/video.mp4)
#   --audio WAV         speech recording muxed into the video
#   --fps F             frame rate of the video (encode's default: 30)
#   --innermouth PATH   the innermouth binary, same path on every node
#                       (default: innermouth on PATH, else this checkout's build/innermouth)
#   --partition P       Slurm partition for both jobs
#   --job-name NAME     (default innermouth-render; the encode job gets NAME-encode)
#   --logs DIR          the jobs' stdout/stderr (default OUT/slurm)
#   --sbatch-arg ARG    one more argument for both sbatch calls, e.g. --sbatch-arg=--time=2:00:00
#                       (repeatable)
#   -h, --help          this text
#
# Everything after -- goes to `innermouth render` (--dataset DIR, --size WxH,
# --view yaw,pitch, ...); --frames, --out and -q are added per task.
# Prints the two job ids: "render ARRAY_ID" and "encode ENCODE_ID".
# Resume: render skips finished frames, so after a failure run the same
# command again (or only the failed chunk: --frames A-B --tasks 1); the
# encode job was cancelled with the failed task. See docs/farm.md.
set -euo pipefail

usage() { sed -n '2,31p' "$0" | sed 's/^# \{0,1\}//'; }
die() { echo "slurm-render: $*" >&2; exit 2; }

frames="" count="" chunk="" tasks="" out="" video="" audio="" fps="" bin="" partition=""
name=innermouth-render logs="" sbatch_args=() render_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h | --help) usage; exit 0 ;;
    --) shift; render_args=("$@"); break ;;
    --*=*) set -- "${1%%=*}" "${1#*=}" "${@:2}"; continue ;;
    --frames | --count | --chunk | --tasks | --out | --video | --audio | --fps | --innermouth | --partition | \
      --job-name | --logs | --sbatch-arg)
      [ $# -ge 2 ] || die "$1 needs a value"
      case "$1" in
        --frames) frames=$2 ;; --count) count=$2 ;; --chunk) chunk=$2 ;; --tasks) tasks=$2 ;;
        --out) out=$2 ;; --video) video=$2 ;; --audio) audio=$2 ;; --fps) fps=$2 ;;
        --innermouth) bin=$2 ;; --partition) partition=$2 ;; --job-name) name=$2 ;; --logs) logs=$2 ;;
        --sbatch-arg) sbatch_args+=("$2") ;;
      esac
      shift 2 ;;
    *) die "unknown option $1 (see --help; render's own options go after --)" ;;
  esac
done

# The frame range, and the chunk size and task count that cover it.
if [ -n "$count" ]; then
  [ -z "$frames" ] || die "give --frames or --count, not both"
  [[ "$count" =~ ^[0-9]+$ && "$count" -ge 1 ]] || die "--count: expected a positive number"
  first=0 last=$((10#$count - 1))
else
  [[ "$frames" =~ ^([0-9]+)-([0-9]+)$ ]] || die "--frames: expected A-B (or --count N)"
  first=$((10#${BASH_REMATCH[1]})) last=$((10#${BASH_REMATCH[2]}))
  [ "$first" -le "$last" ] || die "--frames: $frames is empty"
fi
n=$((last - first + 1))
[ -z "$chunk" ] || [ -z "$tasks" ] || die "give --chunk or --tasks, not both"
if [ -n "$tasks" ]; then
  [[ "$tasks" =~ ^[0-9]+$ && "$tasks" -ge 1 ]] || die "--tasks: expected a positive number"
  chunk=$(((n + 10#$tasks - 1) / 10#$tasks))
fi
chunk=${chunk:-8}
[[ "$chunk" =~ ^[0-9]+$ && "$chunk" -ge 1 ]] || die "--chunk: expected a positive number"
chunk=$((10#$chunk))
ntasks=$(((n + chunk - 1) / chunk))

# Paths as the nodes will see them (absolute: the jobs may start elsewhere).
[ -n "$out" ] || die "--out DIR is required"
out=$(realpath -ms "$out")
video=$(realpath -ms "${video:-$out/video.mp4}")
logs=$(realpath -ms "${logs:-$out/slurm}")
[ -z "$audio" ] || audio=$(realpath -ms "$audio")
if [ -z "$bin" ]; then
  bin=$(command -v innermouth || echo "$(dirname "$0")/../build/innermouth")
fi
bin=$(realpath -ms "$bin")
[ -x "$bin" ] || die "no innermouth binary at $bin (--innermouth PATH)"
for a in "${render_args[@]}"; do
  case "$a" in --frames | --frames=* | --out | --out=*) die "render's $a is set per task; leave it out after --" ;; esac
done
mkdir -p "$out" "$logs"

common=(--parsable ${partition:+--partition="$partition"} "${sbatch_args[@]}")

# The array: task i renders frames first+i*chunk .. (that + chunk - 1, at most last).
render_id=$(sbatch "${common[@]}" --job-name="$name" --array="0-$((ntasks - 1))" --output="$logs/render-%A_%a.log" <<EOF | cut -d';' -f1
#!/usr/bin/env bash
set -euo pipefail
a=\$(( $first + SLURM_ARRAY_TASK_ID * $chunk ))
b=\$(( a + $chunk - 1 < $last ? a + $chunk - 1 : $last ))
echo "render frames \$a-\$b on \$(hostname)"
exec $(printf '%q ' "$bin" render "${render_args[@]}") --frames "\$a-\$b" --out $(printf '%q' "$out") -q
EOF
)
[ -n "$render_id" ] || die "sbatch returned no job id for the render array"

# The encode, once every task of the array has succeeded (cancelled if one fails).
encode_id=$(sbatch "${common[@]}" --job-name="$name-encode" --dependency="afterok:$render_id" \
  --kill-on-invalid-dep=yes --output="$logs/encode-%j.log" <<EOF | cut -d';' -f1
#!/usr/bin/env bash
exec $(printf '%q ' "$bin" encode --frames "$out/frames" --out "$video" ${audio:+--audio "$audio"} ${fps:+--fps "$fps"})
EOF
)
[ -n "$encode_id" ] || die "sbatch returned no job id for the encode job"

echo "render $render_id"
echo "encode $encode_id"
