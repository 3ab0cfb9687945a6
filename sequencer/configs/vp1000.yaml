# The VolumePro 1000 as modelled by default (vpsim render SCENE --mode cycle -c this file).
# Every key is optional; unknown keys are errors. docs/cycle-model.md explains each unit.
pipelines: 4              # one sample per cycle each
core_mhz: 250
section:
  width: auto             # rays along x_s (even), or auto: the largest section that fits
  height: auto            # rays along y_s (even), or auto
buffers:
  voxel_slice_bytes: 163840   # k+1 slabs of a section's footprint
  slabs_ahead: 3              # k
  zslice_entries: 20480       # z-interpolated voxels, both halves of the double buffer
  accumulator_rays: 4096      # rays per ray-accumulator set (two sets)
  accumulator_banks: 0        # banks per accumulator set, 1 read + 1 write port each (0 = 2 x pipelines)
  voxel_slice_write_ports: 2  # arriving bursts written per cycle
  voxel_slice_read_ports: 8   # 16-byte words read per cycle by the z-interpolator
tables:                   # per-view table SRAMs, entries (replicated per pipeline)
  lut_large_entries: 4096 # the one classification table that may have 4096 entries
  lut_small_entries: 256  # the other classification tables
  lut_small_count: 3
  opacity_entries: 4096   # opacity-correction table
  gm_entries: 256         # gradient-magnitude modulation table
  rmap_entries: 6144      # each reflectance cube map (6 faces x 32 x 32)
voxel_stepper:
  request_queue: 64       # outstanding read bursts
  issue_per_cycle: 2      # read bursts sent per core cycle
zinterp:
  voxels_per_cycle: 16
pixel_writer:
  issue_per_cycle: 1      # stamp writes per core cycle
latency:                  # core cycles (registers) per pipeline stage
  gradient: 4             # only when the scene needs gradients
  interpolation: 3
  classification: 1
  opacity_correction: 1   # only in composite modes with opacity correction
  shading: 6              # only when shaded
  filters: 1              # only when a sample filter is enabled
  compositing: 3
space_leaping:
  block: off              # off (the VP1000) or a power of two 2..64: host-built bitmap of non-transparent blocks of block^3 cells (docs/cycle-model.md, Space leaping)
units: needed             # needed: build only the units the scene uses; all: every unit
deadlock_limit: 200000    # driver steps without progress before the deadlock report (floor: docs/cycle-model.md, Deadlock limit)
host:
  timed_load: true        # load the volume through the DDR model (outside the frame)
stats:
  epoch_cycles: 10000     # epoch counters in stats.json every this many cycles (0 = none; docs/exploration.md)
sim:
  inert_samples: skip     # simulation speed only: skip | compute (same images, cycles, counters)
memory:
  channels: 8             # any count (the skew uses a coprime step for other counts)
  part: DDR-266-75E       # DDR-266-75E, DDR-266-75Z, DDR-333-6T
  geometry:               # 512 Mb x16 parts: 64 MiB per channel, a 512 MiB board
    banks: 4
    rows: 8192            # 32768 for the paper's 2 GB board
    columns: 1024         # 512 for 256 Mb x16 (1 KB page)
  channel_width: 16
  burst_length: 8
  address_map: ro-ba^ro-co-ch
  queue_depth: 16
  refresh: true
  scheduler: fr-fcfs      # fr-fcfs | fcfs
  row_policy: open        # open | closed
