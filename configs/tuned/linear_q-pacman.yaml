# @package _global_
# Approximate Q-learning on the small Pac-Man with the decks' features (5 weights): 64 copies, 100k
# frames. The step size stays 0.1 (the features are in [0, 1]; the rewards reach +-500).
total_frames: 100000
algo:
  features: pacman
eval:
  interval_frames: 20000
