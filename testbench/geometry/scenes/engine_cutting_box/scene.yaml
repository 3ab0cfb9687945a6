name: engine_cutting_box
description: engine 256x256x128 with a translucent cutting box through the block (docs/geometry.md)
volume:
  file: ../shared/data/engine/engine.vti
camera:
  image: [256, 256]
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
geometry:
  - mesh: ../../meshes/box.obj
    frame: voxel
    # the unit cube scaled to voxels x 30..160, y 60..200, z 20..110
    model: [[130, 0, 0, 30], [0, 140, 0, 60], [0, 0, 90, 20], [0, 0, 0, 1]]
    material: {colour: [1.0, 0.85, 0.3], opacity: 0.3}
