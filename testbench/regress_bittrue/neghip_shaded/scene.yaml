name: neghip_shaded
description: neghip 66^3 u8, composite front-to-back shaded, 4096 table (bit-true regression)
volume:
  file: ../shared/data/neghip/neghip.slc
camera: {image: [128, 128], azimuth: 30, elevation: 20}
classification:
  order: interpolate_first
  table:
    size: 4096
    domain: native
    points:
      - [0, 0, 0, 0, 0]
      - [40, 0.2, 0.4, 1.0, 0.0]
      - [80, 0.2, 0.6, 1.0, 0.3]
      - [160, 1.0, 0.8, 0.3, 0.6]
      - [255, 1.0, 0.3, 0.2, 0.9]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.25, diffuse: 0.7, specular: 0.3, exponent: 20}
blend: {mode: front_to_back}
