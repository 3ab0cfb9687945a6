name: ct_head_gantry_tilt
description: head CT 512x512x28 i16 HU, gantry tilt 18.5 deg, irregular slices (rendered with the mean step), composite shaded
volume:
  file: ../shared/data/ct_head_gantry_tilt
  accept_irregular_spacing: true
camera:
  image: [512, 512]
  azimuth: 30
  elevation: 10
classification:
  order: interpolate_first
  table:
    size: 4096
    domain: native
    points:   # [native value, r, g, b, alpha]
      - [-1500, 0, 0, 0, 0]
      - [-200, 0, 0, 0, 0]
      - [0, 0.9, 0.6, 0.5, 0.03]
      - [80, 0.9, 0.6, 0.5, 0.03]
      - [300, 1.0, 0.95, 0.9, 0.7]
      - [2121, 1.0, 1.0, 1.0, 0.95]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.25, diffuse: 0.7, specular: 0.3, exponent: 20}
blend: {mode: front_to_back}
