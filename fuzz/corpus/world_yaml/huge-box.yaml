bounds_min: [0, 0]
bounds_max: [10, 10]
boxes:
  - {pose: [5, 5, 0], size_x_m: 1e9, size_y_m: 1, height_m: 1}
