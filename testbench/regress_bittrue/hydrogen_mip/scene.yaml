name: hydrogen_mip
description: hydrogen u8, MIP unshaded, z sampling 2
volume:
  file: ../shared/data/hydrogen/hydrogen.vti
camera: {image: [128, 128], azimuth: 20, elevation: -35}
classification:
  table:
    size: 4096
    points: [[0.0, 0, 0, 0, 0], [0.5, 0.2, 0.8, 1.0, 0.5], [1.0, 1.0, 1.0, 1.0, 1.0]]
blend: {mode: mip}
z_sampling: 2
