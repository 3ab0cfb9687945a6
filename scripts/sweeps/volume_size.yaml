# Frame cycles against volume size at a fixed 64^2 image (docs/exploration.md).
name: volume_size
output: sweep-volume_size
scenes: [scenes/sphere/scene.yaml, scenes/shepp/scene.yaml]
mode: cycle
grid:
  p:
    volume.phantom.size: [[32, 32, 32], [48, 48, 48], [64, 64, 64], [96, 96, 96], [128, 128, 128]]
