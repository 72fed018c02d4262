# REINFORCE (Williams 1992): Monte-Carlo policy gradient on complete episodes.  deeprl/algos/reinforce.py
name: reinforce
lr: 0.001               # Adam step size (annealed linearly to 0 with anneal=true)
gamma: 0.99
baseline: true          # subtract a learned V(s) from the reward-to-go (the "critic" network)
frames_per_batch: 4096  # frames per update, summed over env copies; only complete episodes count
anneal: true            # linear lr decay to 0 over total_frames
value_loss: l2          # l2 | smooth_l1 (the baseline's regression loss)
normalize_advantage: true
max_grad_norm: 0.5
init: torch             # torch (layers' own defaults) | orthogonal (gain sqrt 2; policy output 0.01, value output 1)
shared_torso: false     # true: one torso (network, torso_features outputs) feeds both heads
torso_features: 64
distribution: auto      # auto (from the action spec) | categorical | one_hot_categorical
