# The one place that says which data floornav may be tuned on.
#
# Every data set and every simulator seed range is split into `tune` and `validation`.
# Parameters, thresholds and design choices are chosen on `tune` only; every reported figure is
# the `validation` figure, with `tune` beside it. Paths are relative to the shared data folder
# (../shared/data beside the checkout). Nothing in `validation` may be used to choose anything.

# Labelled floor photos (vision/hospital-floor/images/floorN.png with masks/floorN.png).
# Consecutive numbers are consecutive shots of the same corridors, so the split is by blocks
# of ten (scenes stay on one side): blocks 1-10, 21-30, 41-50, 61-65 tune; the others validation.
hospital_floor:
  tune: [1-10, 21-30, 41-50, 61-65]
  validation: [11-20, 31-40, 51-60]

# Building maps (maps/<folder>). The four acceptance worlds' maps and the maps the project has
# been developed on are tune; the validation half spans every kind of map (clean corridors,
# cluttered SLAM labs, long corridors, wide open halls, 0.1 m cells, simulated homes).
maps:
  tune:
    - willow_garage
    - derived_intel
    - derived_aces
    - derived_seattle
    - derived_belgioioso
    - cob_ipa_office
    - aws_bookstore
    - nav2_warehouse
    - nav2_turtlebot3_world
  validation:
    - jsk_eng6_3f
    - uos_avz5floor
    - strands_g4s
    - derived_fhw
    - derived_acapulco
    - derived_infinite_corridor
    - aws_small_house
    - aws_small_warehouse
    - nav2_depot

# Real laser logs (logs/raw, logs/corrected, logs/relations): split in time, each log's first
# half (by timestamp) tune, its second half validation.
logs:
  intel: {tune: first_half, validation: second_half}
  aces: {tune: first_half, validation: second_half}

# Moving AI planning benchmarks (planning/maps/<family>/<name>.map): per family, tune and
# validation maps.
moving_ai:
  tune: [dao/arena, dao/den312d, dao/brc202d, dao/lak303d, da2/ca_cave, da2/ht_chantry,
         rooms/8room_000, rooms/32room_000, mazes/maze512-1-0, mazes/maze512-16-0]
  validation: [dao/arena2, dao/den520d, dao/hrt201n, dao/ost003d, da2/ht_mansion_n,
               da2/lt_gallowstemplar_n, da2/lt_hangedman, rooms/16room_000, rooms/64room_000,
               mazes/maze512-4-0, mazes/maze512-32-0]

# Simulator seeds (acceptance goals, mission runs, rendered frames, people, noise).
seeds:
  tune: [1, 99]
  validation: [1000, 1099]

# Simulated worlds for the mission and acceptance: the built-in office and the maps above used
# as worlds. Validation worlds are validation maps.
worlds:
  tune: [office, willow_garage, derived_intel, derived_aces]
  validation: [jsk_eng6_3f, uos_avz5floor, strands_g4s]
