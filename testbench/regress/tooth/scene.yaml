name: tooth
description: tooth 103x94x161 u8 (NRRD), composite shaded
volume:
  file: ../shared/data/tooth/tooth.nrrd
camera:
  image: [192, 192]
  azimuth: 60
  elevation: -15
classification:
  order: interpolate_first
  table:
    size: 4096
    domain: native
    points:   # [native value, r, g, b, alpha]
      - [0, 0, 0, 0, 0]
      - [60, 0, 0, 0, 0]
      - [90, 0.9, 0.7, 0.5, 0.05]
      - [140, 1.0, 0.95, 0.85, 0.5]
      - [255, 1.0, 1.0, 1.0, 0.9]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.25, diffuse: 0.7, specular: 0.3, exponent: 20}
blend: {mode: front_to_back}
