name: phantom_depth_slab_oblique
description: 8-bit Marschner-Lobb phantom, composite unshaded, oblique view, a depth slab between D0 (greater_equal, 0.4 of the range) and D1 (less, 0.6), combine and
volume:
  phantom: {kind: marschner-lobb, size: [40, 40, 40], bits: 8}
camera: {image: [64, 64], azimuth: 30, elevation: 20, extent: 32}
classification:
  table:
    points: [[0.0, 1, 1, 1, 0.0], [0.5, 0.9, 0.6, 0.3, 0.2], [1.0, 1.0, 1.0, 0.6, 0.7]]
blend: {mode: front_to_back}
depth_buffers:
  d0: {test: greater_equal, clear: 6710886}
  d1: {test: less, clear: 10066329}
  combine: and
