# The colour layers are functional renders of layer_in.yaml and layer_back.yaml, made with the
# project's renderer and EXR writer by make_layers.sh (checked in; see that script).
name: phantom_colour_layers
description: 8-bit Marschner-Lobb phantom 24^3, composite unshaded, oblique view, between a front colour layer (colour_in, faint blue) and a back colour layer (colour_back, dense red)
volume:
  phantom: {kind: marschner-lobb, size: [24, 24, 24], bits: 8}
camera: {image: [32, 32], azimuth: 30, elevation: 20, extent: 16}
classification:
  table:
    points: [[0.0, 1, 1, 1, 0.0], [0.45, 1, 1, 1, 0.0], [0.55, 0.9, 0.6, 0.3, 0.2], [1.0, 1.0, 1.0, 0.6, 0.7]]
blend: {mode: front_to_back}
early_ray_termination: {enabled: false}
colour_in: layer_in.exr
colour_back: layer_back.exr
