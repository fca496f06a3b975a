image: m.pgm
resolution: 0.1
origin: [0, 0, 0]
mode: raw
image_width: 3
image_height: 2
