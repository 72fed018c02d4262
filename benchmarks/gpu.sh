#!/usr/bin/env bash
# The GPU checks, for a machine the device tool lends (one script, under 8 minutes on one GPU before its last two lines, which are bounded at 6 more):
# every deep algorithm trains a short run on cuda end to end (collection, updates, evaluation,
# checkpoints), then each one's update is timed eager, through torch.compile and through CUDA graphs.
#   bash benchmarks/gpu.sh            # writes under $OUT (the device tool's) or benchmarks/results/gpu/
set -euo pipefail
out="${OUT:-benchmarks/results/gpu}"
mkdir -p "$out"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$out/gpu.txt"
python -c "import torch; assert torch.cuda.is_available(), 'no cuda'; print('torch', torch.__version__, 'cuda', torch.version.cuda)" | tee -a "$out/gpu.txt"
short="total_frames=4096 eval.interval_frames=2048 eval.episodes=4 checkpoint.interval_frames=2048 progress=off eval.video=false"
for run in "dqn cartpole" "reinforce cartpole" "a2c cartpole" "ppo cartpole" "ppo pendulum" "sac pendulum" "td3 pendulum" "dqn breakout" "ppo breakout"; do
  set -- $run
  warmup=""; case "$1" in dqn|sac|td3) warmup="algo.warmup_frames=1024";; esac  # off-policy: learn within the run
  timeout 120 python -m deeprl.train algo="$1" env="$2" device=cuda $short $warmup hydra.run.dir="$out/runs/$1-$2" 2>&1 \
    | tail -1 | sed "s/^/$1 $2: /" | tee -a "$out/runs.txt" || echo "$1 $2: FAILED" | tee -a "$out/runs.txt"
done
timeout 330 python benchmarks/update_cost.py --device cuda --compile --cudagraphs --out "$out/update-cost-cuda.json" | tee "$out/update-cost-cuda.txt"
# the torch envs' steps stage by stage on cuda (TorchRL's rollout, deeprl's tensor steps, compile_math), and
# collection alone through TorchRL's collector and collector.backend=preallocated
timeout 240 python benchmarks/env_stages.py --device cuda --copies 4096 --out "$out/env-stages-cuda.md" | tail -3
timeout 120 python benchmarks/collection.py --device cuda --copies 256 4096 --out "$out/collection-cuda.md" | tail -3
