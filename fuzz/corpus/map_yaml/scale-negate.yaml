image: m.png
resolution: 0.1
origin: [0, 0, 0]
mode: scale
negate: 1
