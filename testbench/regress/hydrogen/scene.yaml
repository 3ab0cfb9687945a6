name: hydrogen
description: hydrogen 64^3 f32 quantised to 16 bits (VTI zlib), composite unshaded
volume:
  file: ../shared/data/hydrogen/hydrogen.vti
camera:
  image: [128, 128]
  azimuth: 20
  elevation: 35
classification:
  order: interpolate_first
  table:
    size: 4096
    domain: native
    points:   # [native value, r, g, b, alpha]
      - [0.0, 0, 0, 0, 0]
      - [0.02, 0.1, 0.2, 0.8, 0.02]
      - [0.2, 0.3, 0.9, 0.4, 0.2]
      - [1.0, 1.0, 1.0, 0.6, 0.8]
blend: {mode: front_to_back}
