# @package _global_
# Hill climbing on the gridworld's softmax table (44 parameters): the returns of a stochastic policy
# in a noisy world spread over [-2, 1], so a setting's score needs 64 episodes, and a perturbation of
# 0.1 in the logits moves the policy less than that noise: epsilon 0.5. ~13 s.
algo:
  epsilon: 0.5
  episodes: 64
  iterations: 100
eval:
  interval_frames: 200000
