# An opaque ball: rays that meet it terminate within a few samples.
name: sphere
volume: {phantom: {kind: sphere, size: [64, 64, 64]}}
camera: {image: [64, 64], azimuth: 30, elevation: 20}
classification:
  table: {size: 256, points: [[0, 0, 0, 0, 0], [0.5, 0.8, 0.6, 0.4, 0.6], [1, 1, 1, 1, 0.9]]}
early_ray_termination: {enabled: true, threshold: 0.95}
