# Content-based space leaping (docs/performance.md, "Space leaping"): frame cycles and voxel
# bytes read against the bitmap's block size on the four benchmark scenes, 4 scenes x 5
# settings = 20 cycle-tier points. "off" is the VP1000; every value is quoted (bare off is a
# YAML boolean, and the results table wants one type per column).
name: space_leaping
output: sweep-space-leaping
scenes:
  - ../../testbench/regress/aneurism/scene.yaml
  - ../../testbench/regress/engine/scene.yaml
  - ../../testbench/regress/bonsai/scene.yaml
  - ../../testbench/regress/ct_head_headsq/scene.yaml
mode: cycle
grid:
  hw:
    space_leaping.block: ["off", "4", "8", "16", "32"]
