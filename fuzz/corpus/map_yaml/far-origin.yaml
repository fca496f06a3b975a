image: m.pgm
resolution: 0.05
origin: [1e12, -3, 0]
