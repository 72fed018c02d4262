# Proximal Policy Optimization (Schulman et al. 2017): clipped surrogate, GAE.  deeprl/algos/ppo.py
name: ppo
lr: 0.001               # Adam step size (annealed linearly to 0 with anneal=true)
gamma: 0.99
gae_lambda: 0.95
frames_per_batch: 1024  # frames collected per update round, summed over env copies
minibatch_size: 256     # frames per gradient step (a divisor of frames_per_batch)
epochs: 4               # passes over each batch
clip_epsilon: 0.2
anneal: true            # linear lr decay to 0 over total_frames
anneal_clip: false      # anneal clip_epsilon the same way
entropy_coef: 0.01
value_coef: 0.5
value_loss: l2          # l2 | smooth_l1
clip_value: null        # null, or clip the value update to this range around the old value
normalize_advantage: true
max_grad_norm: 0.5
init: torch             # torch (layers' own defaults) | orthogonal (gain sqrt 2; policy output 0.01, value output 1)
shared_torso: false     # true: one torso (network, torso_features outputs) feeds both heads
torso_features: 64
distribution: auto      # auto (from the action spec) | categorical | one_hot_categorical
