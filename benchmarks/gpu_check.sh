#!/usr/bin/env bash
# The CUDA path (`device: auto`) on a machine with a GPU, in at most ~10 minutes (issue 42).
# From the repository root, installed as the README says (on a GPU machine pip's
# torch==2.13.0 is its CUDA build):
#
#     bash benchmarks/gpu_check.sh            # GPU_CHECK_STEPS=N to time N env steps instead
#
# It prints the device, runs the CUDA tests (tests/test_cuda.py and every discriminator's
# separation test on CUDA), times DIFO against plain SAC side by side on PointMaze
# (benchmarks/speed.py: the ratio), then trains a short PointMaze DIFO run with `difo train`
# and prints its env steps/s. CI never runs it (it has no GPU); on a machine without one it
# stops at the first step, saying so.
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL=${MUJOCO_GL:-egl}
steps=${GPU_CHECK_STEPS:-12800}

python - <<'PY'
import sys

import torch

if not torch.cuda.is_available():
    sys.exit(f"gpu_check: no CUDA device visible to torch {torch.__version__}; run it on a machine with a GPU")
p = torch.cuda.get_device_properties(0)
print(f"device: {p.name}, {p.total_memory / 2**30:.0f} GiB, compute capability {p.major}.{p.minor}; "
      f"torch {torch.__version__}, CUDA {torch.version.cuda}", flush=True)
PY

echo "== CUDA tests"
python -m pytest -q -p no:cacheprovider tests/test_cuda.py \
  "tests/test_methods.py::test_discriminator_learns_to_reward_expert_transitions_above_agent_ones" -k cuda

echo "== DIFO and plain SAC on PointMaze, $steps env steps each, side by side"
python benchmarks/speed.py recipes/pointmaze.yaml --steps "$steps"

echo "== a short PointMaze DIFO run: difo train, $((2 * steps)) env steps"
runs=$(mktemp -d)
trap 'rm -rf "$runs"' EXIT
difo train recipes/pointmaze.yaml --seed 0 --runs "$runs" --set budget.env_steps=$((2 * steps)) \
  --set eval.every="$steps" --set eval.episodes=5
python - "$runs" <<'PY'
import json
import sys
from pathlib import Path

(meta,) = Path(sys.argv[1]).glob("*/*/meta.json")
rows = [json.loads(line) for line in (meta.parent / "metrics.jsonl").read_text().splitlines()]
info = json.loads(meta.read_text())
print(f"difo train on {info['device']} ({info.get('precision')}): {rows[-1]['env_steps']:,} env steps, "
      f"{rows[-1]['train/steps_per_s']:,.0f} env steps/s at the end")
PY
