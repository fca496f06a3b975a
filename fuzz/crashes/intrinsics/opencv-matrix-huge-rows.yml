%YAML:1.0
---
¯mage_width: 1e12
image_height:X2000000000
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 600., 0., 320., 0., 600., 240., 0., 0., 1. ]
