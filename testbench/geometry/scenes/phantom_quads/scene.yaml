name: phantom_quads
description: a 32^3 sphere phantom with a translucent quad in front of an opaque one (the geometry command test)
volume:
  phantom: {kind: sphere, size: [32, 32, 32], bits: 8}
camera: {image: [64, 64], azimuth: 20, elevation: 10}
classification: {table: {points: [[0, 0, 0, 0, 0], [1, 0.2, 1, 0.2, 0.3]]}}
geometry:
  - mesh: ../../meshes/box.obj    # a flat box 40 x 40 x 1 voxels through the middle
    frame: voxel
    model: [[40, 0, 0, -4], [0, 40, 0, -4], [0, 0, 1, 20], [0, 0, 0, 1]]
    material: {colour: [1, 0, 0], opacity: 0.5}
  - mesh: ../../meshes/box.obj    # an opaque slab behind it
    frame: voxel
    model: [[40, 0, 0, -4], [0, 40, 0, -4], [0, 0, 2, 8], [0, 0, 0, 1]]
    material: {colour: [0, 0, 1], opacity: 1}
