image: fuzz.pgm
mode: trinary
resolution: 0.05
origin: [-1.5, 2, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
image_width: 3
image_height: 2
image_checksum: fnv1a64:0000000000000000
