bounds_min: [-1e5, -1e5]
bounds_max: [1e5, 1e5]
