// Simulated worlds: the static scene (floor, walls, furniture), walking people, lights, the
// robot's start pose and named goals. All coordinates are in the `world` frame, which is the
// map frame of the ground truth: floor plane z = 0, x/y in metres, yaw counter-clockwise.
//
// A World is a plain configurable struct: its YAML file format is exactly its VisitFields list
// (docs/world-format.md), so unknown keys are rejected with the key path and line.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "floornav/core/config.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::sim {

// The look of a surface. Colours are 8-bit sRGB-ish values in [0, 255], written [r, g, b].
struct Material {
  std::vector<int> color_rgb = {190, 190, 185};
  // "plain", "speckle" (fine noise), "carpet" (two-scale noise), "tiles" (square tiles with
  // grout lines), "planks" (wood planks along x). Walls and objects use the same kinds.
  std::string texture = "speckle";
  double texture_scale_m = 0.3;    // tile or plank width; noise grain for speckle/carpet is /30
  double texture_contrast = 0.12;  // relative brightness variation of the texture, 0..1
  std::vector<int> grout_rgb = {120, 120, 115};  // tiles only: grout colour
  double grout_width_m = 0.006;                  // tiles only
  double gloss = 0.0;  // 0..1: strength of specular highlights of point lights (floor only)
};
Expected<void> Validate(const Material& m);

// A wall: a polyline of segments, each a vertical prism of the given thickness centred on it.
struct Wall {
  std::vector<Point2> points;  // >= 2 vertices, world frame, m
  double thickness_m = 0.1;
  double height_m = 2.5;
  Material material{.color_rgb = {225, 222, 210}, .texture = "plain", .texture_contrast = 0.03};
};
Expected<void> Validate(const Wall& w);

// A box (cabinet, shelf, bin): a vertical rectangular prism standing on the floor.
struct Box {
  Pose2 pose;             // centre of the footprint and its yaw, world frame
  double size_x_m = 0.5;  // along the box's own x (after yaw)
  double size_y_m = 0.5;
  double height_m = 0.8;
  Material material{.color_rgb = {120, 80, 50}, .texture = "plain", .texture_contrast = 0.05};
};
Expected<void> Validate(const Box& b);

// A vertical cylinder standing on the floor (pillar, bin, plant pot).
struct Cylinder {
  Point2 center;
  double radius_m = 0.2;
  double height_m = 2.5;
  Material material{.color_rgb = {200, 200, 200}, .texture = "plain", .texture_contrast = 0.03};
};
Expected<void> Validate(const Cylinder& c);

// A table: four round legs under a rectangular top that overhangs them. The floor under the
// top stays visible between the legs, which makes it a hard case for floor-based vision; the
// ground-truth occupancy (RasterizeWorld) holds only the legs.
struct Table {
  Pose2 pose;             // centre of the top, world frame
  double size_x_m = 1.4;  // top length along the table's x
  double size_y_m = 0.8;
  double height_m = 0.74;  // floor to the top surface
  double top_thickness_m = 0.04;
  double leg_radius_m = 0.025;
  double leg_inset_m = 0.08;  // from the top's edges to the leg centres
  Material material{.color_rgb = {150, 110, 70},
                    .texture = "planks",
                    .texture_scale_m = 0.15,
                    .texture_contrast = 0.08};
};
Expected<void> Validate(const Table& t);

// A walking person: a cylinder moving at constant speed along a closed loop of waypoints
// (last back to first). A person waits instead of walking into the robot.
struct Person {
  std::vector<Point2> waypoints;  // >= 1 (one = standing still)
  double speed_mps = 0.8;
  double radius_m = 0.22;
  double height_m = 1.75;
  double start_offset_m = 0.0;  // where on the loop the person is at time 0 (arc length)
  Material material{.color_rgb = {60, 70, 140}, .texture = "plain", .texture_contrast = 0.05};
};
Expected<void> Validate(const Person& p);

// People added to the world on random closed loops (sim/crowd.h, AddCrowd).
struct CrowdOptions {
  int count = 0;
  double min_speed_mps = 0.5;  // each person walks at a speed drawn uniformly in [min, max]
  double max_speed_mps = 1.2;
  std::uint64_t seed = 1;
  double radius_m = 0.22;
  double clearance_m = 0.15;  // between a person's body and any static obstacle
  int anchors = 3;            // points a loop passes through (>= 2)
  // The anchors after the first lie this far (straight line) from the first.
  double min_leg_m = 3.0;
  double max_leg_m = 12.0;
  double start_clearance_m = 2.0;  // nobody stands this close to world.start at time 0
  double resolution_m = 0.1;       // the grid the loops are planned on
};
// kConfig naming the field: count 0..1000, 0 < min <= max speed, radius and resolution positive,
// clearance >= 0, anchors >= 2, 0 <= min_leg <= max_leg (max positive).
Expected<void> Validate(const CrowdOptions& o);

// A point light at (position, height_m). Brightness at a surface point falls off as
// intensity / (1 + (d / falloff_m)^2) times the cosine of the incidence angle.
struct PointLight {
  Point2 position;
  double height_m = 2.4;
  double intensity = 0.6;
  double falloff_m = 4.0;
};
Expected<void> Validate(const PointLight& l);

struct Lighting {
  double ambient = 0.55;           // uniform part of the brightness, 0..2
  double base_darkening = 0.35;    // 0..1: how much obstacles darken the floor at their base
  double base_darkening_m = 0.12;  // e-folding distance of that darkening
  std::vector<PointLight> lights;
};
Expected<void> Validate(const Lighting& l);

// A flat white (or coloured) square painted on the floor: a calibration target (paper §2,
// side 0.21 m). It is floor: label kLabelFloor, never an obstacle.
struct FloorSquare {
  Pose2 pose;  // centre and yaw, world frame
  double side_m = 0.21;
  std::vector<int> color_rgb = {250, 250, 250};
};
Expected<void> Validate(const FloorSquare& s);

struct Goal {
  std::string name;
  Point2 position;
};
Expected<void> Validate(const Goal& g);

// An occupancy map used as walls (a ROS map_server world): every occupied cell is a square
// vertical prism. Filled by LoadWorld from the map YAML; not a world-YAML key.
struct GridWalls {
  mapping::OccupancyGrid grid;
  double height_m = 2.0;
  Material material;
  // When set, the map's unknown cells and a one-cell ring around the image are solid too (the
  // void: prisms of void_material the camera, the sonar and the collision check all meet), so
  // the floor is only what the map calls free. When clear, unknown cells are floor.
  bool solid_unknown = false;
  Material void_material{.color_rgb = {28, 28, 32}, .texture = "plain", .texture_contrast = 0.0};
};

struct World {
  std::string name = "unnamed";
  // The floor extends over [min, max] (world frame); beyond it the camera sees nothing
  // (label kLabelBeyond). When both are zero, LoadWorld sets them from the geometry + 1 m.
  Point2 bounds_min;
  Point2 bounds_max;
  Material floor;
  std::vector<Wall> walls;
  std::vector<Box> boxes;
  std::vector<Cylinder> cylinders;
  std::vector<Table> tables;
  std::vector<Person> people;
  // People to add on random loops (AddCrowd); LoadWorld adds them to `people` and clears this.
  std::optional<CrowdOptions> crowd;
  Lighting lighting;
  std::vector<FloorSquare> floor_squares;
  Pose2 start;  // robot start pose (base_link in world)
  std::vector<Goal> goals;
  std::optional<GridWalls> grid_walls;  // ROS map worlds only (not in the YAML)

  // A named goal, or nullopt.
  std::optional<Point2> FindGoal(const std::string& goal_name) const;
};
// Also checks the limits of docs/limits.md: every coordinate within limits::kMaxCoordinateM,
// every size within kMaxWorldExtentM, at most kMaxWorldPrimitives primitives.
Expected<void> Validate(const World& w);
// The floor's bounds (after FillDefaultBounds) span at most limits::kMaxWorldExtentM per side;
// LoadWorld and ParseWorldYaml check it.
Expected<void> CheckWorldExtent(const World& w);

template <class V>
void VisitFields(Material& m, V& v) {
  v("color_rgb", m.color_rgb);
  v("texture", m.texture);
  v("texture_scale_m", m.texture_scale_m);
  v("texture_contrast", m.texture_contrast);
  v("grout_rgb", m.grout_rgb);
  v("grout_width_m", m.grout_width_m);
  v("gloss", m.gloss);
}
template <class V>
void VisitFields(Wall& w, V& v) {
  v("points", w.points);
  v("thickness_m", w.thickness_m);
  v("height_m", w.height_m);
  v("material", w.material);
}
template <class V>
void VisitFields(Box& b, V& v) {
  v("pose", b.pose);
  v("size_x_m", b.size_x_m);
  v("size_y_m", b.size_y_m);
  v("height_m", b.height_m);
  v("material", b.material);
}
template <class V>
void VisitFields(Cylinder& c, V& v) {
  v("center", c.center);
  v("radius_m", c.radius_m);
  v("height_m", c.height_m);
  v("material", c.material);
}
template <class V>
void VisitFields(Table& t, V& v) {
  v("pose", t.pose);
  v("size_x_m", t.size_x_m);
  v("size_y_m", t.size_y_m);
  v("height_m", t.height_m);
  v("top_thickness_m", t.top_thickness_m);
  v("leg_radius_m", t.leg_radius_m);
  v("leg_inset_m", t.leg_inset_m);
  v("material", t.material);
}
template <class V>
void VisitFields(Person& p, V& v) {
  v("waypoints", p.waypoints);
  v("speed_mps", p.speed_mps);
  v("radius_m", p.radius_m);
  v("height_m", p.height_m);
  v("start_offset_m", p.start_offset_m);
  v("material", p.material);
}
template <class V>
void VisitFields(CrowdOptions& o, V& v) {
  v("count", o.count);
  v("min_speed_mps", o.min_speed_mps);
  v("max_speed_mps", o.max_speed_mps);
  v("seed", o.seed);
  v("radius_m", o.radius_m);
  v("clearance_m", o.clearance_m);
  v("anchors", o.anchors);
  v("min_leg_m", o.min_leg_m);
  v("max_leg_m", o.max_leg_m);
  v("start_clearance_m", o.start_clearance_m);
  v("resolution_m", o.resolution_m);
}
template <class V>
void VisitFields(PointLight& l, V& v) {
  v("position", l.position);
  v("height_m", l.height_m);
  v("intensity", l.intensity);
  v("falloff_m", l.falloff_m);
}
template <class V>
void VisitFields(Lighting& l, V& v) {
  v("ambient", l.ambient);
  v("base_darkening", l.base_darkening);
  v("base_darkening_m", l.base_darkening_m);
  v("lights", l.lights);
}
template <class V>
void VisitFields(FloorSquare& s, V& v) {
  v("pose", s.pose);
  v("side_m", s.side_m);
  v("color_rgb", s.color_rgb);
}
template <class V>
void VisitFields(Goal& g, V& v) {
  v("name", g.name);
  v("position", g.position);
}
template <class V>
void VisitFields(World& w, V& v) {
  v("name", w.name);
  v("bounds_min", w.bounds_min);
  v("bounds_max", w.bounds_max);
  v("floor", w.floor);
  v("walls", w.walls);
  v("boxes", w.boxes);
  v("cylinders", w.cylinders);
  v("tables", w.tables);
  v("people", w.people);
  v("crowd", w.crowd);
  v("lighting", w.lighting);
  v("floor_squares", w.floor_squares);
  v("start", w.start);
  v("goals", w.goals);
}

// Options for using a ROS map_server YAML as a world.
struct RosMapWorldOptions {
  double wall_height_m = 2.0;
  // The building is what the map shows: unknown space and the space outside the image are
  // solid void, not floor (GridWalls::solid_unknown). False renders them as floor the robot
  // can drive on (space the map does not say exists).
  bool solid_unknown = true;
  std::optional<Pose2> start;  // default: the free cell farthest from any occupied cell
};

// "office" (or "builtin:office"): the built-in default world. A path ending in .yaml/.yml is
// read: a file with an `image:` key is a ROS map_server map (occupied cells -> walls, unknown
// cells and the outside -> void unless map_options.solid_unknown is false, honouring
// origin, resolution, negate and the thresholds; non-zero origin yaw refused), anything else a
// world YAML (docs/world-format.md). Errors name the file and the key: kNotFound, kParse,
// kConfig, kUnsupported.
Expected<World> LoadWorld(const std::string& name_or_path,
                          const RosMapWorldOptions& map_options = {});
// A world YAML from text (for tests); `source` names it in errors.
Expected<World> ParseWorldYaml(const std::string& text, const std::string& source);
// A world from an occupancy grid (ROS map worlds).
World WorldFromGrid(mapping::OccupancyGrid grid, const RosMapWorldOptions& options,
                    const std::string& name);
// The world as YAML (grid walls are not written).
std::string WorldToYaml(const World& world);

// The built-in office: about 20 m x 15 m, a corridor along x, four rooms with 0.9 m doors,
// furniture, a pillar, a table, one person walking the corridor, goals in the rooms.
World MakeOfficeWorld();

// Sets bounds from the geometry (+1 m margin) when they are unset (both zero).
void FillDefaultBounds(World& world);

// Ground-truth occupancy of the static obstacles that stand on the floor (walls, boxes,
// cylinders, table legs, grid walls and their void): a cell is occupied when its centre lies inside
// an obstacle footprint or the footprint crosses the cell; free elsewhere inside the bounds. People
// and table tops are not included. Grid origin = bounds_min.
mapping::OccupancyGrid RasterizeWorld(const World& world, double resolution_m);

}  // namespace floornav::sim
