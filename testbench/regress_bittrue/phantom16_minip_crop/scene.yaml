name: phantom16_minip_crop
description: 16-bit Marschner-Lobb phantom, 12-bit field, MinIP of red, crop box, narrow datapath
volume:
  phantom: {kind: marschner-lobb, size: [41, 41, 41], bits: 16}
fields: [{position: 4, bits: 12, format: unsigned_fraction}]
camera: {image: [80, 80], azimuth: 33, elevation: 21, zoom: 1.1}
classification:
  table:
    size: 4096
    points: [[0.0, 1, 0, 0, 0.1], [0.5, 0.2, 0.6, 0.9, 0.6], [1.0, 0.0, 1.0, 0.2, 0.95]]
blend: {mode: minip, channel: r}
crop: {lo: [4, 4, 4], hi: [36, 30, 36]}
