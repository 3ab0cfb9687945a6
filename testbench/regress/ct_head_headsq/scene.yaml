name: ct_head_headsq
description: CT head 64x64x93 u16 12-bit headerless slices, anisotropic 3.2/3.2/1.5, composite shaded
volume:
  raw:
    pattern: ../shared/data/ct_head_headsq/quarter.{}
    first: 1
    last: 93
    dims: [64, 64, 93]
    type: uint16
    endian: little
    mask: 0x7fff
    spacing: [3.2, 3.2, 1.5]
camera:
  image: [128, 128]
  azimuth: -30
  elevation: 10
classification:
  order: interpolate_first
  table:
    size: 4096
    domain: native
    points:   # [native value, r, g, b, alpha]
      - [0, 0, 0, 0, 0]
      - [600, 0, 0, 0, 0]
      - [900, 0.9, 0.6, 0.5, 0.05]
      - [1200, 0.9, 0.6, 0.5, 0.05]
      - [1500, 1.0, 1.0, 0.95, 0.8]
      - [4095, 1.0, 1.0, 1.0, 0.95]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.25, diffuse: 0.7, specular: 0.3, exponent: 20}
blend: {mode: front_to_back}
