# Makes layer_back.exr, the back colour layer (colour_back) of the case: see make_layers.sh.
name: phantom_colour_layers_back
description: dense red Marschner-Lobb phantom 24^3 from above, rendered as the back colour layer
volume:
  phantom: {kind: marschner-lobb, size: [24, 24, 24], bits: 8}
camera: {image: [32, 32], azimuth: 10, elevation: 60, extent: 16}
classification:
  table:
    points: [[0.0, 1, 0.3, 0.2, 0.0], [0.3, 1, 0.3, 0.2, 0.3], [1.0, 1, 0.5, 0.3, 0.9]]
blend: {mode: front_to_back}
