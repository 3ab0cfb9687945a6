name: tooth_sum_and_count
description: tooth u16, sum-and-count, z sampling 0.5
volume:
  file: ../shared/data/tooth/tooth.nrrd
camera: {image: [160, 160], azimuth: 60, elevation: 10}
classification:
  table:
    size: 4096
    points: [[0.0, 0, 0, 0, 0], [0.2, 0, 0, 0, 0.1], [1.0, 1, 1, 1, 0.9]]
blend: {mode: sum_and_count}
z_sampling: 0.5
