name: carotid
description: carotid 76x49x45 f32 0..580 (legacy VTK), MIP
volume:
  file: ../shared/data/carotid/carotid.vtk
camera:
  image: [128, 128]
  azimuth: 15
  elevation: 30
classification:
  order: interpolate_first
  table:
    size: 4096
    domain: native
    points:   # [native value, r, g, b, alpha]
      - [0, 0, 0, 0, 0]
      - [580, 1, 1, 1, 1]
blend: {mode: mip}
