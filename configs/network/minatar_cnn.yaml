# MinAtar's network (Young & Tian 2019): Conv 3x3x16 -> 128 hidden units. The default for the
# pixel games (env=catch|breakout|freeway|space_invaders|asterix|seaquest); network=mlp still works there.
_target_: deeprl.nets.MinAtarCNN
channels: 16
hidden: 128
layer_norm: false  # true: LayerNorm before each ReLU (PQN's Q-network)
