name: phantom_depth_far_bound
description: 8-bit Marschner-Lobb phantom, composite unshaded, axis-aligned view, far depth bound D1 at half the depth range (test less)
volume:
  phantom: {kind: marschner-lobb, size: [40, 40, 40], bits: 8}
camera: {image: [64, 64], azimuth: 0, elevation: 0, extent: 32}
classification:
  table:
    points: [[0.0, 1, 1, 1, 0.0], [0.5, 0.9, 0.6, 0.3, 0.2], [1.0, 1.0, 1.0, 0.6, 0.7]]
blend: {mode: front_to_back}
depth_buffers:
  d1: {test: less, clear: 8388608}
