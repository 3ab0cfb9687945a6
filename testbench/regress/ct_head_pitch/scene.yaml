name: ct_head_pitch
description: skull phantom CT 175x248x58 u8, grid rotated 16.5 deg, anisotropic, composite shaded
volume:
  file: ../shared/data/ct_head_pitch/CT_pitch.nii.gz
camera:
  image: [256, 256]
  azimuth: 90
  elevation: 10
classification:
  order: interpolate_first
  table:
    size: 4096
    domain: native
    points:   # [native value, r, g, b, alpha]
      - [0, 0, 0, 0, 0]
      - [80, 0, 0, 0, 0]
      - [120, 0.9, 0.8, 0.7, 0.3]
      - [255, 1.0, 1.0, 1.0, 0.9]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.25, diffuse: 0.7, specular: 0.3, exponent: 20}
blend: {mode: front_to_back}
