# Frame cycles against volume size at a fixed 128^2 image (docs/exploration.md; smaller
# images would be more than 2 voxels per pixel step for the 128^3 volume).
name: volume_size
output: sweep-volume_size
scenes: [scenes/sphere/scene.yaml, scenes/shepp/scene.yaml]
mode: cycle
fixed: {p: {camera.image: [128, 128]}}
grid:
  p:
    volume.phantom.size: [[32, 32, 32], [48, 48, 48], [64, 64, 64], [96, 96, 96], [128, 128, 128]]
