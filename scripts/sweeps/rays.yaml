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
    camera.image: [[32, 32], [48, 48], [64, 64], [96, 96], [128, 128]]
    early_ray_termination.threshold: [0.3, 0.6, 0.9, 1.0]
