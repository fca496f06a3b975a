walls:
  - points: [[0, 0], [4, 0], [4, 3]]
goals:
  - {name: a, position: [1, 1]}
