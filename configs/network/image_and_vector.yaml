# A Dict observation's image part through a CNN and its other parts beside it (SB3's MultiInputPolicy):
# env=gym picks it for such an env and sets image_shape from its space; the Nature CNN's convolutions from
# 36 pixels a side on, MinAtar's 3x3 below, then `hidden` ReLU units.
_target_: deeprl.nets.ImageAndVector
image_shape: null  # [height, width, channels] of the image part (env=gym fills it)
hidden: 256
