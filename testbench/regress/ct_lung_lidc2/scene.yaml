name: ct_lung_lidc2
description: CT chest (LIDC) 256x256x133 u8, spacing 1.406/1.406/2.5, composite shaded
volume:
  file: ../shared/data/ct_lung_lidc2/LIDC2.vti
camera:
  image: [512, 512]
  azimuth: 20
  elevation: -70
classification:
  order: interpolate_first
  table:
    size: 4096
    domain: native
    points:   # [native value, r, g, b, alpha]
      - [0, 0, 0, 0, 0]
      - [60, 0, 0, 0, 0]
      - [100, 0.8, 0.5, 0.4, 0.05]
      - [180, 1.0, 0.95, 0.9, 0.6]
      - [255, 1.0, 1.0, 1.0, 0.9]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.25, diffuse: 0.7, specular: 0.3, exponent: 20}
blend: {mode: front_to_back}
