#!/bin/sh
# tools/video.sh RUNDIR [OUT.mp4] [FPS] - turns a run's frames into a video.
# RUNDIR may also be a merge burst folder (RUNDIR/merges/merge_001).
# H.264, yuv420p (plays everywhere), dimensions rounded down to even numbers
# (yuv420p needs them), crf 18 (visually lossless: crests stay crisp),
# nearest-neighbour scaling so the cells stay sharp.
set -eu
if [ $# -lt 1 ]; then
    echo "usage: tools/video.sh RUNDIR [OUT.mp4] [FPS]   (also: make video RUN=RUNDIR)" >&2
    exit 2
fi
run=$1
out=${2:-$run/ripples.mp4}
fps=${3:-10}
if [ -e "$run/frames/frame_000000.png" ]; then
    pattern="$run/frames/frame_%06d.png"
elif [ -e "$run/frame_000.png" ]; then   # a merge burst
    pattern="$run/frame_%03d.png"
else
    echo "video: no frames in $run/frames (run with --frames N) and $run is no merge burst" >&2
    exit 2
fi
if ! command -v ffmpeg >/dev/null 2>&1; then
    echo "video: ffmpeg is not installed; on Debian: sudo apt-get install ffmpeg" >&2
    exit 3
fi
ffmpeg -loglevel error -y -framerate "$fps" -i "$pattern" \
    -vf "scale=trunc(iw/2)*2:trunc(ih/2)*2:flags=neighbor" \
    -c:v libx264 -pix_fmt yuv420p -crf 18 "$out.part.mp4"
mv -f "$out.part.mp4" "$out"
echo "video: wrote $out"
