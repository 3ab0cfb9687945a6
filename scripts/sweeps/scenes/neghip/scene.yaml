# neghip 66^3 (real data), composite shaded, as testbench/regress/neghip at a sweepable size
# (zoom 1.15: at zoom 1 a 64^2 image is just over 2 voxels per pixel step, CantSubsample).
name: neghip
volume: {file: ../shared/data/neghip/neghip.slc}
camera: {image: [64, 64], azimuth: 30, elevation: 20, zoom: 1.15}
classification:
  table:
    size: 4096
    domain: native
    points: [[0, 0, 0, 0, 0], [40, 0.2, 0.4, 1.0, 0.0], [80, 0.2, 0.6, 1.0, 0.3],
             [160, 1.0, 0.8, 0.3, 0.6], [255, 1.0, 0.3, 0.2, 0.9]]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.25, diffuse: 0.7, specular: 0.3, exponent: 20}
early_ray_termination: {enabled: true, threshold: 0.95}
