# @package hydra.sweeper
# PPO on CartPole: python -m deeprl.tune algo=ppo env=cartpole tune.objective=solve_seconds
# Hydra's Optuna-sweeper syntax (deeprl/tune.py says why deeprl.tune reads it instead of the plugin).
# Around configs/tuned/ppo-cartpole.yaml's values; minibatch_size must divide frames_per_batch.
params:
  algo.lr: tag(log, interval(3e-4, 1e-2))
  algo.epochs: range(2, 11, 2)
  algo.minibatch_size: choice(128, 256, 512)
  algo.clip_epsilon: interval(0.1, 0.3)
  algo.entropy_coef: choice(0.0, 0.01)
  algo.gamma: choice(0.98, 0.99)
