image: m.pgm
resolution: 1e-12
origin: [0, 0, 0]
