# @package _global_
# PPO on Atari with rl-zoo's hyperparameters (DLR-RM/rl-baselines3-zoo, hyperparams/ppo.yml, its `atari`
# entry), in deeprl's units: 8 copies x 128 steps per batch, 4 epochs of minibatches of 256, lr 2.5e-4
# and the clip range 0.1 both annealed linearly to 0 (rl-zoo's lin_), value coefficient 0.5, entropy 0.01;
# SB3's defaults otherwise (gamma 0.99, GAE lambda 0.95, gradient norm 0.5, normalised advantages,
# orthogonal initialisation, the Nature CNN shared by the policy and the value heads). deeprl's shared
# torso puts one more layer (512 -> 512) between the CNN and the heads than SB3's CnnPolicy. The
# preprocessing and the evaluation: configs/tuned/dqn-atari.yaml. Frames/s: docs/environments.md.
total_frames: 10000000
env:
  num_envs: 8
algo:
  frames_per_batch: 1024
  epochs: 4
  minibatch_size: 256
  lr: 0.00025
  anneal: true
  clip_epsilon: 0.1
  anneal_clip: true
  value_coef: 0.5
  entropy_coef: 0.01
  gamma: 0.99
  gae_lambda: 0.95
  max_grad_norm: 0.5
  normalize_advantage: true
  init: orthogonal
  shared_torso: true
  torso_features: 512
eval:
  epsilon: 0.05
  interval_frames: 250000
checkpoint:
  interval_frames: 250000
