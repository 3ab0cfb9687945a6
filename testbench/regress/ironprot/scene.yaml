name: ironprot
description: ironprot 68^3 u8 (legacy VTK), composite shaded
volume:
  file: ../shared/data/ironprot/ironProt.vtk
camera:
  image: [128, 128]
  azimuth: -40
  elevation: 25
classification:
  order: interpolate_first
  table:
    size: 4096
    domain: native
    points:   # [native value, r, g, b, alpha]
      - [0, 0, 0, 0, 0]
      - [30, 0.9, 0.6, 0.3, 0.0]
      - [90, 0.9, 0.6, 0.3, 0.2]
      - [200, 1.0, 1.0, 0.9, 0.8]
      - [255, 1.0, 1.0, 1.0, 0.9]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.25, diffuse: 0.7, specular: 0.3, exponent: 20}
blend: {mode: front_to_back}
