name: aneurism_catheter
description: aneurism 256^3 with an opaque polygonal catheter along its longest vessel (docs/geometry.md)
volume:
  file: ../shared/data/aneurism/aneurism.vti
camera:
  image: [384, 384]
  azimuth: 35
  elevation: -20
classification:
  order: interpolate_first
  table:
    size: 4096
    domain: native
    points:   # [native value, r, g, b, alpha]
      - [0, 0, 0, 0, 0]
      - [40, 0, 0, 0, 0]
      - [80, 0.9, 0.3, 0.2, 0.3]
      - [160, 1.0, 0.8, 0.6, 0.8]
      - [255, 1.0, 1.0, 1.0, 0.95]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.25, diffuse: 0.7, specular: 0.3, exponent: 20}
blend: {mode: front_to_back}
geometry:
  - mesh: ../../meshes/catheter.obj   # testbench/geometry/meshes/make_catheter.py
    frame: voxel
    material: {colour: [0.2, 0.9, 1.0], opacity: 1}
