# Advantage actor-critic (synchronous A3C, Mnih et al. 2016): one gradient step per batch.  deeprl/algos/a2c.py
name: a2c
lr: 0.001               # Adam step size (annealed linearly to 0 with anneal=true)
gamma: 0.99
advantage: gae          # gae | nstep (TD(1) to the end of each copy's rollout, bootstrapped there)
gae_lambda: 0.95        # used by advantage=gae
frames_per_batch: 128   # frames per update, summed over env copies (n = frames_per_batch / num_envs steps each)
anneal: true            # linear lr decay to 0 over total_frames
entropy_coef: 0.01
value_coef: 0.5
value_loss: l2          # l2 | smooth_l1
normalize_advantage: true
max_grad_norm: 0.5
init: torch             # torch (layers' own defaults) | orthogonal (gain sqrt 2; policy output 0.01, value output 1)
shared_torso: false     # true: one torso (network, torso_features outputs) feeds both heads
torso_features: 64
distribution: auto      # auto (from the action spec) | categorical | one_hot_categorical
