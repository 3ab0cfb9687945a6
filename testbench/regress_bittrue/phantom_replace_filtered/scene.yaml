name: phantom_replace_filtered
description: Shepp-Logan 32^3, classify-first, shaded, blend replace behind a sample-alpha filter (the farthest sample of alpha >= 0.3 wins), exact axis view
volume:
  phantom: {kind: shepp-logan, size: [32, 32, 32], bits: 8}
camera: {image: [48, 48], azimuth: 0, elevation: 0, extent: 24}
classification:
  order: classify_first
  opacity_weighted: true
  table:
    size: 4096
    points:
      - [0.00, 0.0, 0.0, 0.0, 0.0]
      - [0.23, 0.0, 0.0, 0.0, 0.0]
      - [0.28, 1.00, 0.55, 0.20, 0.60]
      - [0.34, 1.00, 0.55, 0.20, 0.60]
      - [0.39, 0.0, 0.0, 0.0, 0.0]
      - [0.80, 0.0, 0.0, 0.0, 0.0]
      - [1.00, 0.85, 0.90, 1.00, 0.12]
shading:
  enabled: true
  lights:
    - {direction: [-0.4, 0.5, 1.0], intensity: 1.0}
  material: {emissive: 0.25, diffuse: 0.7, specular: 0.35, exponent: 24}
blend: {mode: replace}
filters: {sample_alpha: [0.3, 1.0]}
z_sampling: 2.0
