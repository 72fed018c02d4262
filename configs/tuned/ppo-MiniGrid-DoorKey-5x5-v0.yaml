# @package _global_
# PPO on MiniGrid's DoorKey-5x5 with rl-zoo's hyperparameters (DLR-RM/rl-baselines3-zoo, hyperparams/ppo.yml,
# its minigrid defaults), in deeprl's units: MiniGrid's FlatObsWrapper (the 7x7x3 grid of object, colour
# and state indices, flattened, beside the mission's characters one-hot: 2835 numbers), observations
# and rewards normalised (rl-zoo's normalize: VecNormalize), 8 copies x 128 steps per batch, minibatches
# of 64, ten epochs, a constant learning rate of 2.5e-4, no entropy bonus; SB3's MlpPolicy: two tanh
# layers of 64, orthogonal initialisation. MiniGrid's envs truncate themselves at max_steps (250 here:
# 10 x 5 x 5) and register no time limit in their spec, so env.max_episode_steps says it.
total_frames: 99328  # 97 whole batches: within rl-zoo's 100k (the collector rounds a budget up to whole batches)
env:
  imports: minigrid
  wrappers: minigrid.wrappers:FlatObsWrapper
  num_envs: 8
  max_episode_steps: 250
  normalize_observations: true
  normalize_rewards: true
algo:
  frames_per_batch: 1024
  minibatch_size: 64
  epochs: 10
  lr: 0.00025
  anneal: false
  gamma: 0.99
  gae_lambda: 0.95
  clip_epsilon: 0.2
  entropy_coef: 0.0
  value_coef: 0.5
  max_grad_norm: 0.5
  init: orthogonal
network:
  hidden_sizes: [64, 64]
  activation: tanh
eval:
  interval_frames: 4096
