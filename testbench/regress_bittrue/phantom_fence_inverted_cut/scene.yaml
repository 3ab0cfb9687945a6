name: phantom_fence_inverted_cut
description: 8-bit Marschner-Lobb phantom, back to front, inverted 3-D fence crop and an oblique cut plane kept outside with falloff, axis-aligned view
volume:
  phantom: {kind: marschner-lobb, size: [40, 40, 40], bits: 8}
camera: {image: [64, 64], azimuth: 90, elevation: 0, extent: 32}
classification:
  table:
    points: [[0.0, 0.2, 0.4, 1, 0.0], [0.6, 0.9, 0.6, 0.3, 0.3], [1.0, 1.0, 1.0, 0.6, 0.8]]
blend: {mode: back_to_front}
crop: {preset: inverted_fence, lo: [14, 14, 14], hi: [25, 25, 25]}
cut_planes:
  - {plane: [1, 0.7, 0.4, -40], thickness: 6, falloff: 3, keep: outside}
