# Any torch.nn.Module works here: network._target_=mypkg.nets.MyNet (see docs/extending.md, "Custom networks").
# It is built as _target_(obs_shape=..., num_outputs=..., **the other keys).
_target_: deeprl.nets.MLP
hidden_sizes: [256, 256]
activation: relu
layer_norm: false  # true: LayerNorm before each hidden activation (PQN's Q-network)
