# @package _global_
# DQN on CartPole-v1, tuned for time-to-solve (python benchmarks/solve_cartpole.py; README).
# Few, large-batch gradient steps at a high step size: each DQNLoss step costs ~3 ms on 2 CPU cores
# (batch 512 through the online and target networks), so 8 steps of 512 per 128 frames at lr 5e-3
# (decaying to 1e-4) buy more learning per second than many small steps. Exploration decays over
# the first 5k frames and the target network follows fast (tau 0.1). Chosen over seeds 0-9 against
# the previous 12 steps at lr 2e-3 with 10k frames of exploration and tau 0.05: median frames to
# solve 22.5k (was 40k), median time 7.6 s (was 20 s, two runs sharing the 2 cores); held-out seeds
# 10-19: 2.6k-48k frames, median 27.5k (python -m deeprl.bench, README).
# Training stops at the first periodic evaluation that solves the task (20 greedy episodes with
# mean >= 475); the final evaluation then replays fresh episodes.
total_frames: 80000
env:
  num_envs: 16
algo:
  frames_per_batch: 128
  updates_per_batch: 8
  batch_size: 512
  lr: 0.005
  lr_end: 0.0001
  tau: 0.1
  eps_anneal_frames: 5000
network:
  hidden_sizes: [128, 128]
eval:
  interval_frames: 2500
  stop_on_solve: true
