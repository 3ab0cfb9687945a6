# Samples per second and memory-boundness against voxels per pixel (docs/exploration.md):
# a 128^3 volume seen along an axis into 128^2 pixels, zoomed from 0.5 to 2 voxels per pixel
# (camera.extent = 64 x voxels per pixel; the chip resamples at most 2 voxels per pixel step), 8- and 16-bit voxels, on the default board
# (8 channels DDR-266), 12 channels (+50 % bandwidth) and DDR-333 (+25 %).
name: voxels_per_pixel
output: sweep-voxels_per_pixel
scenes: [scenes/uniform/scene.yaml]
mode: cycle
grid:
  p:
    camera.extent: [32, 48, 64, 96, 128]
    volume.phantom.bits: [8, 16]
  hw:
    memory.channels: [8, 12]
    memory.part: [DDR-266-75E, DDR-333-6T]
