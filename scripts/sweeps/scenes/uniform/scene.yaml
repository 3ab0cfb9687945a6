# Every sample processed: a phantom seen along an axis with a transparent-enough table and no
# early ray termination, so frame cycles are samples / pipelines unless memory limits them.
# Sized by -p (volume.phantom.size, volume.phantom.bits, camera.image, camera.extent).
name: uniform
volume: {phantom: {kind: gaussians, size: [128, 128, 128], bits: 8}}
camera: {image: [128, 128], azimuth: 0, elevation: 0, extent: 64}
classification:
  table: {size: 256, points: [[0, 0, 0, 0, 0.02], [1, 1, 1, 1, 0.05]]}
early_ray_termination: {enabled: false}
