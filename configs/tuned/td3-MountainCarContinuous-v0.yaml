# @package _global_
# TD3 on Gymnasium's MountainCarContinuous-v0 with rl-zoo's hyperparameters (DLR-RM/rl-baselines3-zoo,
# hyperparams/td3.yml, MountainCarContinuous-v0), in deeprl's units: Ornstein-Uhlenbeck exploration
# of sigma 0.5 (rl-zoo's noise_type and noise_std: the car must push one way for many steps to find
# the flag, which independent noise almost never does), one gradient step of 256 per frame, a learning
# rate of 1e-3; SB3's TD3 defaults for the rest (a buffer of 1M, 100 random steps first, tau 0.005, the
# actor every second step, target smoothing 0.2 clipped at 0.5). 4 copies x 16 frames per batch with 64
# gradient steps keep the ratio. Two differences, chosen on seed 0 for this machine's time: two layers
# of 64 in place of rl-zoo's 400 and 300 (whose gradient step costs ~20 ms on one core here, 300k
# frames ~100 minutes), and half rl-zoo's budget (seed 0 first evaluated at 93.3 after 136k frames).
total_frames: 150000
env:
  num_envs: 4
algo:
  frames_per_batch: 64
  updates_per_batch: 64
  batch_size: 256
  buffer_size: 1000000
  warmup_frames: 100
  lr: 0.001
  gamma: 0.99
  tau: 0.005
  policy_delay: 2
  exploration: ornstein_uhlenbeck
  exploration_noise: 0.5
  policy_noise: 0.2
  noise_clip: 0.5
network:
  hidden_sizes: [64, 64]
eval:
  interval_frames: 10000
