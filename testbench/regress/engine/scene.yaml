name: engine
description: engine 256x256x128 u8 (VTI), composite unshaded (benchmark scene)
volume:
  file: ../shared/data/engine/engine.vti
camera:
  image: [512, 512]
  azimuth: 30
  elevation: 30
classification:
  order: interpolate_first
  table:
    size: 4096
    domain: native
    points:   # [native value, r, g, b, alpha]
      - [0, 0, 0, 0, 0]
      - [60, 0, 0, 0, 0]
      - [100, 0.3, 0.5, 0.9, 0.05]
      - [180, 0.9, 0.8, 0.6, 0.4]
      - [255, 1.0, 1.0, 1.0, 0.8]
blend: {mode: front_to_back}
