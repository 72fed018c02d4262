# @package _global_
# Rainbow on MinAtar Breakout with MinAtar's CNN: DQN's schedule (tuned/dqn-breakout.yaml: 8 copies, 8
# gradient steps of 64 per 32 frames, lr 5e-4, 3-step returns, 5k random warm-up frames, 500k frames)
# with every Rainbow component on, not tuned further. C51's 51 atoms cover [0, 50]: a brick is +1 and
# nothing is negative, and a greedy policy's discounted return stays well inside. Noisy nets explore,
# so there is no epsilon schedule. Held-out seeds beside DQN's: benchmarks/results/rainbow-2026-12-18/.
total_frames: 500000
env:
  num_envs: 8
algo:
  frames_per_batch: 32
  updates_per_batch: 8
  batch_size: 64
  lr: 0.0005
  warmup_frames: 5000
  v_min: 0.0
  v_max: 50.0
eval:
  interval_frames: 50000
checkpoint:
  interval_frames: 100000
