name: ct_head_ert_sampling8
description: ct_head_headsq, composite shaded, early ray termination at 0.9, z sampling 8, depth of termination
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
camera: {image: [128, 128], azimuth: 15, elevation: 70}
classification:
  table:
    size: 4096
    domain: fraction
    points: [[0.0, 0, 0, 0, 0], [0.3, 0.8, 0.5, 0.4, 0.0], [0.5, 1.0, 0.9, 0.8, 0.9], [1.0, 1, 1, 1, 1]]
shading:
  enabled: true
  lights: [{direction: [0.0, 0.3, 1.0], intensity: 1.0}]
  material: {emissive: 0.3, diffuse: 0.6, specular: 0.2, exponent: 8}
blend: {mode: front_to_back}
early_ray_termination: {enabled: true, threshold: 0.9}
depth_output: termination
