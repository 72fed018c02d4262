# @package _global_
# SAC on a MuJoCo task (env=mujoco, HalfCheetah-v5 by default): the SAC paper's settings, which
# rl-zoo keeps for HalfCheetah (Haarnoja et al. 2018, table 1; hyperparams/sac.yml): [256, 256] ReLU,
# Adam 3e-4, batch 256, one gradient step per frame, tau 0.005, automatic temperature toward
# -action_dim, 10k uniform-random frames first. They are not tuned further here: a HalfCheetah run
# of 100k frames takes this machine about half an hour (benchmarks/results/pendulum-2026-12-14.md).
total_frames: 1000000
env:
  num_envs: 1
algo:
  frames_per_batch: 64
  updates_per_batch: 64
  batch_size: 256
  lr: 0.0003
  alpha_lr: 0.0003
  warmup_frames: 10000
  buffer_size: 1000000
network:
  hidden_sizes: [256, 256]
  activation: relu
eval:
  interval_frames: 20000
