name: phantom_active_subvolume_depth
description: 8-bit Marschner-Lobb phantom 32^3, composite unshaded, oblique view, an odd unaligned active sub-volume with a border value inside a depth slab between D0 (greater_equal, 0.4 of the range, written first_hit) and D1 (less, 0.6), combine and
volume:
  phantom: {kind: marschner-lobb, size: [32, 32, 32], bits: 8}
camera: {image: [40, 40], azimuth: 30, elevation: 20, extent: 24}
classification:
  table:
    points: [[0.0, 1, 1, 1, 0.0], [0.5, 0.9, 0.6, 0.3, 0.2], [1.0, 1.0, 1.0, 0.6, 0.7]]
blend: {mode: front_to_back}
border: {mode: value, value: 140}
active_subvolume: {lo: [3, 5, 1], hi: [26, 22, 28]}
depth_buffers:
  d0: {test: greater_equal, clear: 6710886, write: first_hit}
  d1: {test: less, clear: 10066329}
  combine: and
