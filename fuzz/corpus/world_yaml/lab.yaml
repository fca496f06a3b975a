name: lab                        # default: the file's stem
bounds_min: [-1, -1]             # the floor's extent; beyond it the camera sees "beyond".
bounds_max: [11, 9]              # both unset (0): the geometry's bounding box + 1 m
floor:                           # a Material
  color_rgb: [150, 142, 128]
  texture: speckle               # plain | speckle | carpet | tiles | planks
  texture_scale_m: 0.3           # tile / plank width; the speckle grain is scale / 30
  texture_contrast: 0.1          # 0..1 relative brightness variation
  grout_rgb: [120, 120, 115]     # tiles only
  grout_width_m: 0.006           # tiles only
  gloss: 0.25                    # 0..1, specular highlights of the point lights (floor only)
walls:                           # polylines of vertical prisms
  - points: [[0, 0], [10, 0], [10, 8], [0, 8], [0, 0]]
    thickness_m: 0.1             # centred on the polyline; ends extended to close corners
    height_m: 2.5
    material: {color_rgb: [225, 222, 210], texture: plain, texture_contrast: 0.03}
boxes:                           # cabinets, shelves, bins: prisms standing on the floor
  - pose: [2, 1, 0.3]            # footprint centre x, y and yaw
    size_x_m: 1.2                # along the box's own x
    size_y_m: 0.5
    height_m: 0.8
    material: {color_rgb: [120, 80, 50], texture: plain}
cylinders:                       # pillars, pot plants
  - center: [5, 4]
    radius_m: 0.25
    height_m: 2.5
tables:                          # four round legs under an overhanging top
  - pose: [7, 6, 0]              # centre of the top and yaw
    size_x_m: 1.4
    size_y_m: 0.8
    height_m: 0.74               # floor to the top surface
    top_thickness_m: 0.04
    leg_radius_m: 0.025
    leg_inset_m: 0.08            # from the top's edges to the leg centres
people:                          # cylinders walking closed loops of waypoints
  - waypoints: [[1, 4], [9, 4]]  # one point = standing still
    speed_mps: 0.8
    radius_m: 0.22
    height_m: 1.75
    start_offset_m: 0            # arc length along the loop at time 0
lighting:
  ambient: 0.55                  # 0..2
  base_darkening: 0.35           # 0..1: soft darkening of the floor at obstacle bases
  base_darkening_m: 0.12         # its e-folding distance (also up the obstacles' sides)
  lights:                        # point lights: intensity / (1 + (d / falloff)^2) * cos
    - {position: [5, 4], height_m: 2.4, intensity: 0.5, falloff_m: 4}
floor_squares:                   # flat squares painted on the floor (calibration targets)
  - pose: [1.5, 0.2, 0]          # centre and yaw
    side_m: 0.21
    color_rgb: [250, 250, 250]
start: [1, 1, 0]                 # the robot's start pose (base_link in world)
goals:
  - {name: door, position: [9, 7]}
