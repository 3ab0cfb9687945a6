# Shepp-Logan head phantom, semi-transparent: rays terminate late or never.
name: shepp
volume: {phantom: {kind: shepp-logan, size: [64, 64, 64]}}
camera: {image: [64, 64], azimuth: 30, elevation: 20}
classification:
  table: {size: 256, points: [[0, 0, 0, 0, 0], [0.2, 0.3, 0.3, 0.6, 0.05], [1, 1, 0.9, 0.8, 0.4]]}
early_ray_termination: {enabled: true, threshold: 0.95}
