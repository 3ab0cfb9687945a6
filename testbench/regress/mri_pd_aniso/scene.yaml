name: mri_pd_aniso
description: PD MRI head 191x256x54 u8, oblique grid, anisotropic, composite shaded
volume:
  file: ../shared/data/mri_pd_aniso/chris_PD.nii.gz
camera:
  image: [256, 256]
  azimuth: 70
  elevation: 15
classification:
  order: interpolate_first
  table:
    size: 4096
    domain: native
    points:   # [native value, r, g, b, alpha]
      - [0, 0, 0, 0, 0]
      - [40, 0, 0, 0, 0]
      - [80, 0.8, 0.6, 0.5, 0.05]
      - [200, 1.0, 0.9, 0.8, 0.5]
      - [252, 1.0, 1.0, 1.0, 0.7]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
  material: {emissive: 0.25, diffuse: 0.7, specular: 0.3, exponent: 20}
blend: {mode: front_to_back}
