name: phantom_active_subvolume
description: 8-bit Marschner-Lobb phantom, composite shaded, an odd unaligned active sub-volume with a border value, axis-aligned view (exact sample positions)
volume:
  phantom: {kind: marschner-lobb, size: [32, 32, 32], bits: 8}
camera: {image: [48, 48], azimuth: 0, elevation: 0, extent: 24}
classification:
  table:
    points: [[0.0, 1, 1, 1, 0.0], [0.5, 0.9, 0.6, 0.3, 0.2], [1.0, 1.0, 1.0, 0.6, 0.7]]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
blend: {mode: front_to_back}
border: {mode: value, value: 140}
active_subvolume: {lo: [3, 5, 1], hi: [26, 22, 28]}
