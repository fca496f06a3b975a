walls:
  - points: [[0, 0], [10, 0], [1e12, 5]]
