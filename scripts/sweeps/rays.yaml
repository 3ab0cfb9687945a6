# Frame cycles against image size and early-ray-termination threshold, 3 scenes x 5 image
# sizes x 4 thresholds = 60 points (docs/exploration.md; the acceptance sweep).
name: rays
output: sweep-rays
scenes:
  - scenes/sphere/scene.yaml
  - scenes/shepp/scene.yaml
  - scenes/neghip/scene.yaml
mode: cycle
grid:
  p:
    camera.image: [[64, 64], [80, 80], [96, 96], [112, 112], [128, 128]]
    early_ray_termination.threshold: [0.3, 0.6, 0.9, 1.0]
# Images start at 64^2: at zoom 1 a 64^3 volume into fewer pixels is more than 2 voxels per
# pixel step, which the chip refuses (CantSubsample).
