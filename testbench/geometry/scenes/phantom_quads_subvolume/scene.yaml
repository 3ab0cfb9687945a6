name: phantom_quads_subvolume
description: phantom_quads (a translucent quad in front of an opaque one through a 32^3 sphere phantom) with the quads half a voxel off the slices and an active sub-volume that cuts the sphere (geometry_subvolume_test)
volume:
  phantom: {kind: sphere, size: [32, 32, 32], bits: 8}
camera: {image: [64, 64], azimuth: 20, elevation: 10}
classification: {table: {points: [[0, 0, 0, 0, 0], [1, 0.2, 1, 0.2, 0.3]]}}
active_subvolume: {lo: [11, 3, 2], hi: [26, 28, 29]}
geometry:
  - mesh: ../../meshes/box.obj    # a flat box 40 x 40 x 1 voxels, faces at z = 20.5 and 21.5
    frame: voxel
    model: [[40, 0, 0, -4], [0, 40, 0, -4], [0, 0, 1, 20.5], [0, 0, 0, 1]]
    material: {colour: [1, 0, 0], opacity: 0.5}
  - mesh: ../../meshes/box.obj    # an opaque slab behind it, faces at z = 8.5 and 10.5
    frame: voxel
    model: [[40, 0, 0, -4], [0, 40, 0, -4], [0, 0, 2, 8.5], [0, 0, 0, 1]]
    material: {colour: [0, 0, 1], opacity: 1}
