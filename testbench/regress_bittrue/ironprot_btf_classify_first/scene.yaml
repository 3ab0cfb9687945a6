name: ironprot_btf_classify_first
description: ironprot u8, back-to-front, classify-first with opacity-weighted colour, 256 table, two lights
volume:
  file: ../shared/data/ironprot/ironProt.vtk
camera: {image: [96, 112], azimuth: -40, elevation: 30}
classification:
  order: classify_first
  opacity_weighted: true
  table:
    size: 256
    points:
      - [0.0, 0, 0, 0, 0]
      - [0.25, 0.9, 0.2, 0.1, 0.05]
      - [0.6, 0.3, 0.9, 0.3, 0.5]
      - [1.0, 1.0, 1.0, 1.0, 1.0]
shading:
  enabled: true
  bidirectional: false
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 0.8}, {direction: [0.6, -0.2, 0.5], intensity: 0.5}]
  material: {emissive: 0.2, diffuse: 0.6, specular: 0.4, exponent: 12}
blend: {mode: back_to_front}
