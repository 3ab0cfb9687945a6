# Makes layer_in.exr, the front layer (colour_in) of the case: see make_layers.sh.
name: phantom_colour_layers_front
description: faint blue Marschner-Lobb phantom 24^3 from the left, rendered as the front colour layer
volume:
  phantom: {kind: marschner-lobb, size: [24, 24, 24], bits: 8}
camera: {image: [32, 32], azimuth: -35, elevation: 10, extent: 16}
classification:
  table:
    points: [[0.0, 0.2, 0.4, 1, 0.0], [0.6, 0.2, 0.4, 1, 0.0], [1.0, 0.3, 0.6, 1, 0.12]]
blend: {mode: front_to_back}
