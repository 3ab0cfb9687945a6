name: phantom_multifield_modulation
description: 16-bit Marschner-Lobb, two fields and tables combined (max, add, multiply), gradient-magnitude modulation of opacity and specular, sample-alpha filter
volume:
  phantom: {kind: marschner-lobb, size: [37, 37, 37], bits: 16}
fields: [{position: 8, bits: 8}, {position: 4, bits: 12}]
camera: {image: [72, 72], azimuth: -28, elevation: 24, zoom: 1.1}
classification:
  order: interpolate_first
  table:
    size: 256
    points: [[0, 0, 0, 0, 0], [0.5, 1.0, 0.3, 0.1, 0.15], [1.0, 1.0, 0.9, 0.3, 0.5]]
  tables:
    - field: 1
      table:
        size: 4096
        points: [[0, 0.1, 0.2, 0.9, 0.0], [0.7, 0.3, 0.9, 0.4, 0.4], [1.0, 0.9, 0.9, 0.9, 0.8]]
  combine: {final: [max_a_b, a_plus_b, mul1_a_b, max_a_b]}
  gradient_field: 1
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.25, diffuse: 0.65, specular: 0.4, exponent: 16}
gradient_modulation: {opacity: true, specular: true, full_scale: 0.08, table: [0.1, 1.0]}
filters: {sample_alpha: [0.01, 1.0]}
blend: {mode: front_to_back}
