#!/bin/bash
# Renders a frame range of a scene as a Slurm array job: each task draws one shard (every N-th
# frame), resumes where a re-queued task left off, and appends to its own manifest.
#
#   SCENE=shot.sdf OUT=frames/shot_%04d.png FRAMES=1-240 sbatch --array=0-15 render.sbatch
#
# Optional: SDFC (the binary, default `sdfc` on PATH), SIZE (WIDTHxHEIGHT), SAMPLES, FPS,
# BACKEND (cpu by default: the same bytes on every machine; gpu on GPU nodes), MANIFEST_DIR.
#SBATCH --job-name=sdfc-render
#SBATCH --output=sdfc-render-%A_%a.log
#SBATCH --requeue
set -euo pipefail
: "${SCENE:?set SCENE to the .sdf file}" "${OUT:?set OUT to a frame pattern such as frames/shot_%04d.png}" "${FRAMES:?set FRAMES to a frame spec such as 1-240}"
SDFC="${SDFC:-sdfc}"
args=(render "$SCENE" -o "$OUT" --frames "$FRAMES" --fps "${FPS:-30}" --backend "${BACKEND:-cpu}"
      --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" --skip-existing
      --manifest "${MANIFEST_DIR:-.}/manifest-${SLURM_ARRAY_JOB_ID}-${SLURM_ARRAY_TASK_ID}.jsonl")
if [[ -n "${SIZE:-}" ]]; then args+=(--width "${SIZE%x*}" --height "${SIZE#*x}"); fi
if [[ -n "${SAMPLES:-}" ]]; then args+=(--samples "$SAMPLES"); fi
# Exit codes: 1 and 2 are the scene's or the command line's fault (retrying cannot help);
# 3 is the GPU (no adapter, or it failed: retry on another node); 4 is a bug in sdfc.
"$SDFC" "${args[@]}" || {
    code=$?
    if [[ $code -eq 3 ]]; then scontrol requeue "${SLURM_JOB_ID}" || true; fi
    exit $code
}
