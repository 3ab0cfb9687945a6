name: ct_head_oblique_cut
description: ct_head_headsq, composite shaded, an oblique 2-voxel slab with 1.5-voxel falloff (an oblique MPR) at an oblique view
volume:
  raw:
    pattern: ../shared/data/ct_head_headsq/quarter.{}
    first: 1
    last: 93
    dims: [64, 64, 93]
    type: uint16
    endian: little
    mask: 0x7fff
    spacing: [3.2, 3.2, 1.5]
camera: {image: [128, 128], azimuth: 30, elevation: 60}
classification:
  table:
    size: 4096
    domain: fraction
    points: [[0.0, 0, 0, 0, 0], [0.12, 0.5, 0.3, 0.2, 0.0], [0.3, 0.8, 0.5, 0.4, 0.6], [0.5, 1.0, 0.9, 0.8, 0.9], [1.0, 1, 1, 1, 1]]
shading:
  enabled: true
  lights: [{direction: [0.0, 0.3, 1.0], intensity: 1.0}]
  material: {emissive: 0.4, diffuse: 0.6, specular: 0.2, exponent: 8}
blend: {mode: front_to_back}
cut_planes:
  - {plane: [0.3, 0.4, 0.85, -60], thickness: 2, falloff: 1.5}
