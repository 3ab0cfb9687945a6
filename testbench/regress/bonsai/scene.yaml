name: bonsai
description: bonsai 256^3 u8 (VTI), MIP (benchmark scene)
volume:
  file: ../shared/data/bonsai/bonsai.vti
camera:
  image: [512, 512]
  azimuth: -25
  elevation: 15
classification:
  order: interpolate_first
  table:
    size: 4096
    domain: native
    points:   # [native value, r, g, b, alpha]
      - [0, 0, 0, 0, 0]
      - [255, 1, 1, 1, 1]
blend: {mode: mip}
