# @package _global_
# PPO on Gymnasium's MountainCarContinuous-v0 with rl-zoo's hyperparameters (DLR-RM/rl-baselines3-zoo,
# hyperparams/ppo.yml, MountainCarContinuous-v0), in deeprl's units: gSDE's exploration (use_sde: a noise
# matrix on the policy's last features, drawn once per rollout, its log stds from -3.29), which finds the
# flag where independent Gaussian noise averages out to standing still; one copy x 8 steps per batch and
# ten epochs over those 8 (rl-zoo's batch_size of 256 is larger than its rollout: one minibatch);
# observations and rewards normalised (normalize: true); gamma 0.9999 (999-step episodes), GAE lambda 0.9,
# clip 0.1, a constant step size of 7.77e-5, entropy bonus 0.00429, value weight 0.19, gradient norm 5;
# SB3's MlpPolicy: two tanh layers of 64, torch's initialisation (ortho_init: false).
total_frames: 20000
env:
  num_envs: 1
  normalize_observations: true
  normalize_rewards: true
algo:
  frames_per_batch: 8
  minibatch_size: 8
  epochs: 10
  lr: 0.0000777
  anneal: false
  gamma: 0.9999
  gae_lambda: 0.9
  clip_epsilon: 0.1
  entropy_coef: 0.00429
  value_coef: 0.19
  max_grad_norm: 5.0
  init: torch
  distribution: normal
  log_std: gsde
  log_std_init: -3.29
network:
  hidden_sizes: [64, 64]
  activation: tanh
eval:
  interval_frames: 1000
