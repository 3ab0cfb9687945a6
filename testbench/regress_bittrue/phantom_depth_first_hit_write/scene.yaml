name: phantom_depth_first_hit_write
description: 8-bit Marschner-Lobb phantom 24^3, composite unshaded, oblique view, D0 written with first_hit (cleared to 0.75 of the range, not tested), D1 written with termination at threshold 0.8 (not tested, early termination off)
volume:
  phantom: {kind: marschner-lobb, size: [24, 24, 24], bits: 8}
camera: {image: [32, 32], azimuth: 30, elevation: 20, extent: 16}
classification:
  table:
    points: [[0.0, 1, 1, 1, 0.0], [0.45, 1, 1, 1, 0.0], [0.55, 0.9, 0.6, 0.3, 0.2], [1.0, 1.0, 1.0, 0.6, 0.7]]
blend: {mode: front_to_back}
early_ray_termination: {enabled: false, threshold: 0.8}
depth_buffers:
  d0: {clear: 12582912, write: first_hit}
  d1: {clear: 16777215, write: termination}
