#include "floornav/sim/world.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <queue>

#include "floornav/core/checked.h"
#include "floornav/core/file_util.h"
#include "floornav/core/limits.h"
#include "floornav/mapping/map_io.h"
#include "floornav/sim/crowd.h"
#include "floornav/sim/internal/scene.h"

namespace floornav::sim {
namespace {

Expected<void> CheckRgb(const std::vector<int>& rgb, const char* key) {
  if (rgb.size() != 3) return MakeError(ErrorCode::kConfig, "{} must be [r, g, b]", key);
  for (int c : rgb) {
    if (c < 0 || c > 255) return MakeError(ErrorCode::kConfig, "{} values must be 0..255", key);
  }
  return {};
}

Expected<void> Positive(double v, const char* key) {
  if (!(v > 0)) return MakeError(ErrorCode::kConfig, "{} must be > 0, got {}", key, v);
  return {};
}

}  // namespace

Expected<void> Validate(const Material& m) {
  if (auto ok = CheckRgb(m.color_rgb, "color_rgb"); !ok) return ok;
  if (auto ok = CheckRgb(m.grout_rgb, "grout_rgb"); !ok) return ok;
  if (internal::TextureKindFromName(m.texture) < 0) {
    return MakeError(ErrorCode::kConfig,
                     "texture '{}' unknown (plain, speckle, carpet, tiles, planks)", m.texture);
  }
  if (auto ok = Positive(m.texture_scale_m, "texture_scale_m"); !ok) return ok;
  if (m.texture_contrast < 0 || m.texture_contrast > 1)
    return MakeError(ErrorCode::kConfig, "texture_contrast must be in [0, 1]");
  if (m.grout_width_m < 0) return MakeError(ErrorCode::kConfig, "grout_width_m must be >= 0");
  if (m.gloss < 0 || m.gloss > 1) return MakeError(ErrorCode::kConfig, "gloss must be in [0, 1]");
  return {};
}

Expected<void> Validate(const Wall& w) {
  if (w.points.size() < 2) return MakeError(ErrorCode::kConfig, "points needs >= 2 vertices");
  for (std::size_t i = 1; i < w.points.size(); ++i) {
    if (Distance(w.points[i], w.points[i - 1]) <= 0)
      return MakeError(ErrorCode::kConfig, "points[{}] repeats the previous vertex", i);
  }
  if (auto ok = Positive(w.thickness_m, "thickness_m"); !ok) return ok;
  return Positive(w.height_m, "height_m");
}

Expected<void> Validate(const Box& b) {
  if (auto ok = Positive(b.size_x_m, "size_x_m"); !ok) return ok;
  if (auto ok = Positive(b.size_y_m, "size_y_m"); !ok) return ok;
  return Positive(b.height_m, "height_m");
}

Expected<void> Validate(const Cylinder& c) {
  if (auto ok = Positive(c.radius_m, "radius_m"); !ok) return ok;
  return Positive(c.height_m, "height_m");
}

Expected<void> Validate(const Table& t) {
  if (auto ok = Positive(t.size_x_m, "size_x_m"); !ok) return ok;
  if (auto ok = Positive(t.size_y_m, "size_y_m"); !ok) return ok;
  if (auto ok = Positive(t.height_m, "height_m"); !ok) return ok;
  if (auto ok = Positive(t.top_thickness_m, "top_thickness_m"); !ok) return ok;
  if (auto ok = Positive(t.leg_radius_m, "leg_radius_m"); !ok) return ok;
  if (t.top_thickness_m >= t.height_m)
    return MakeError(ErrorCode::kConfig, "top_thickness_m must be < height_m");
  if (t.leg_inset_m < t.leg_radius_m || 2 * t.leg_inset_m >= std::min(t.size_x_m, t.size_y_m))
    return MakeError(ErrorCode::kConfig,
                     "leg_inset_m must be >= leg_radius_m and < half the top's size");
  return {};
}

Expected<void> Validate(const Person& p) {
  if (p.waypoints.empty()) return MakeError(ErrorCode::kConfig, "waypoints needs >= 1 point");
  if (p.speed_mps < 0) return MakeError(ErrorCode::kConfig, "speed_mps must be >= 0");
  if (auto ok = Positive(p.radius_m, "radius_m"); !ok) return ok;
  return Positive(p.height_m, "height_m");
}

Expected<void> Validate(const PointLight& l) {
  if (l.intensity < 0) return MakeError(ErrorCode::kConfig, "intensity must be >= 0");
  if (auto ok = Positive(l.falloff_m, "falloff_m"); !ok) return ok;
  return Positive(l.height_m, "height_m");
}

Expected<void> Validate(const Lighting& l) {
  if (l.ambient < 0 || l.ambient > 2) return MakeError(ErrorCode::kConfig, "ambient must be 0..2");
  if (l.base_darkening < 0 || l.base_darkening > 1)
    return MakeError(ErrorCode::kConfig, "base_darkening must be 0..1");
  return Positive(l.base_darkening_m, "base_darkening_m");
}

Expected<void> Validate(const FloorSquare& s) {
  if (auto ok = CheckRgb(s.color_rgb, "color_rgb"); !ok) return ok;
  return Positive(s.side_m, "side_m");
}

Expected<void> Validate(const Goal& g) {
  if (g.name.empty()) return MakeError(ErrorCode::kConfig, "name must not be empty");
  return {};
}

namespace {

// Every coordinate within kMaxCoordinateM and every length within kMaxWorldExtentM, named by
// its key path; the number of primitives within kMaxWorldPrimitives.
class WorldLimits {
 public:
  Expected<void> Check(const World& w) {
    Point("bounds_min", w.bounds_min);
    Point("bounds_max", w.bounds_max);
    for (std::size_t i = 0; i < w.walls.size(); ++i) {
      const std::string key = fmt::format("walls[{}]", i);
      for (std::size_t k = 0; k < w.walls[i].points.size(); ++k) {
        Point(fmt::format("{}.points[{}]", key, k), w.walls[i].points[k]);
      }
      Length(key + ".thickness_m", w.walls[i].thickness_m);
      Length(key + ".height_m", w.walls[i].height_m);
    }
    for (std::size_t i = 0; i < w.boxes.size(); ++i) {
      const std::string key = fmt::format("boxes[{}]", i);
      Point(key + ".pose", w.boxes[i].pose.translation());
      Length(key + ".size_x_m", w.boxes[i].size_x_m);
      Length(key + ".size_y_m", w.boxes[i].size_y_m);
      Length(key + ".height_m", w.boxes[i].height_m);
    }
    for (std::size_t i = 0; i < w.cylinders.size(); ++i) {
      const std::string key = fmt::format("cylinders[{}]", i);
      Point(key + ".center", w.cylinders[i].center);
      Length(key + ".radius_m", w.cylinders[i].radius_m);
      Length(key + ".height_m", w.cylinders[i].height_m);
    }
    for (std::size_t i = 0; i < w.tables.size(); ++i) {
      const std::string key = fmt::format("tables[{}]", i);
      Point(key + ".pose", w.tables[i].pose.translation());
      Length(key + ".size_x_m", w.tables[i].size_x_m);
      Length(key + ".size_y_m", w.tables[i].size_y_m);
      Length(key + ".height_m", w.tables[i].height_m);
    }
    for (std::size_t i = 0; i < w.people.size(); ++i) {
      const std::string key = fmt::format("people[{}]", i);
      for (std::size_t k = 0; k < w.people[i].waypoints.size(); ++k) {
        Point(fmt::format("{}.waypoints[{}]", key, k), w.people[i].waypoints[k]);
      }
      Length(key + ".radius_m", w.people[i].radius_m);
      Length(key + ".height_m", w.people[i].height_m);
      Length(key + ".speed_mps", w.people[i].speed_mps);
      Coordinate(key + ".start_offset_m", w.people[i].start_offset_m);
    }
    for (std::size_t i = 0; i < w.lighting.lights.size(); ++i) {
      const std::string key = fmt::format("lighting.lights[{}]", i);
      Point(key + ".position", w.lighting.lights[i].position);
      Length(key + ".height_m", w.lighting.lights[i].height_m);
      Length(key + ".falloff_m", w.lighting.lights[i].falloff_m);
    }
    for (std::size_t i = 0; i < w.floor_squares.size(); ++i) {
      const std::string key = fmt::format("floor_squares[{}]", i);
      Point(key + ".pose", w.floor_squares[i].pose.translation());
      Length(key + ".side_m", w.floor_squares[i].side_m);
    }
    for (std::size_t i = 0; i < w.goals.size(); ++i) {
      Point(fmt::format("goals[{}].position", i), w.goals[i].position);
    }
    Point("start", w.start.translation());
    if (!status_) return status_;
    std::size_t count = w.walls.size() + w.boxes.size() + w.cylinders.size() + w.tables.size() +
                        w.people.size() + w.lighting.lights.size() + w.floor_squares.size() +
                        w.goals.size();
    for (const auto& wall : w.walls) count += wall.points.size();
    for (const auto& person : w.people) count += person.waypoints.size();
    if (count > limits::kMaxWorldPrimitives) {
      return MakeError(ErrorCode::kConfig,
                       "the world holds {} primitives (walls, vertices, objects, people, "
                       "waypoints, lights, goals), more than the limit of {}",
                       count, limits::kMaxWorldPrimitives);
    }
    return {};
  }

 private:
  void Coordinate(const std::string& key, double v) {
    if (!status_) return;
    if (auto ok = CheckedMagnitude(v, key, limits::kMaxCoordinateM); !ok) {
      status_ = MakeError(ErrorCode::kConfig, "{} m", ok.error().message);
    }
  }
  void Point(const std::string& key, Point2 p) {
    Coordinate(key + ".x", p.x);
    Coordinate(key + ".y", p.y);
  }
  void Length(const std::string& key, double v) {
    if (!status_) return;
    if (auto ok = CheckedMagnitude(v, key, limits::kMaxWorldExtentM); !ok) {
      status_ = MakeError(ErrorCode::kConfig, "{} m", ok.error().message);
    }
  }
  Expected<void> status_;
};

}  // namespace

Expected<void> CheckWorldExtent(const World& w) {
  const double width = w.bounds_max.x - w.bounds_min.x;
  const double height = w.bounds_max.y - w.bounds_min.y;
  if (!(width <= limits::kMaxWorldExtentM && height <= limits::kMaxWorldExtentM)) {
    return MakeError(ErrorCode::kConfig,
                     "the world's bounds span {:.6g} x {:.6g} m, more than the limit of {} m "
                     "per side (bounds_min/bounds_max, or the geometry when they are not given)",
                     width, height, limits::kMaxWorldExtentM);
  }
  return {};
}

Expected<void> Validate(const World& w) {
  if (auto ok = WorldLimits().Check(w); !ok) return ok;
  const bool has_bounds = !(w.bounds_min == Point2{} && w.bounds_max == Point2{});
  if (has_bounds && !(w.bounds_max.x > w.bounds_min.x && w.bounds_max.y > w.bounds_min.y))
    return MakeError(ErrorCode::kConfig, "bounds_max must exceed bounds_min");
  for (std::size_t i = 0; i < w.goals.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (w.goals[i].name == w.goals[j].name)
        return MakeError(ErrorCode::kConfig, "goal name '{}' used twice", w.goals[i].name);
    }
  }
  return {};
}

std::optional<Point2> World::FindGoal(const std::string& goal_name) const {
  for (const auto& g : goals) {
    if (g.name == goal_name) return g.position;
  }
  return std::nullopt;
}

void FillDefaultBounds(World& w) {
  if (!(w.bounds_min == Point2{} && w.bounds_max == Point2{})) return;
  double inf = std::numeric_limits<double>::infinity();
  Point2 lo{inf, inf}, hi{-inf, -inf};
  auto add = [&](Point2 p, double r) {
    lo.x = std::min(lo.x, p.x - r);
    lo.y = std::min(lo.y, p.y - r);
    hi.x = std::max(hi.x, p.x + r);
    hi.y = std::max(hi.y, p.y + r);
  };
  for (const auto& wall : w.walls)
    for (auto p : wall.points) add(p, wall.thickness_m);
  for (const auto& b : w.boxes) add(b.pose.translation(), std::hypot(b.size_x_m, b.size_y_m));
  for (const auto& c : w.cylinders) add(c.center, c.radius_m);
  for (const auto& t : w.tables) add(t.pose.translation(), std::hypot(t.size_x_m, t.size_y_m));
  for (const auto& p : w.people)
    for (auto q : p.waypoints) add(q, p.radius_m);
  for (const auto& s : w.floor_squares) add(s.pose.translation(), s.side_m);
  for (const auto& g : w.goals) add(g.position, 0);
  add(w.start.translation(), 0.5);
  if (w.grid_walls) {
    const auto& g = w.grid_walls->grid.geometry();
    add(g.origin, 0);
    add(g.origin + Point2{g.width_m(), g.height_m()}, 0);
  }
  w.bounds_min = lo - Point2{1, 1};
  w.bounds_max = hi + Point2{1, 1};
}

namespace {

Material Mat(std::vector<int> rgb, std::string texture, double scale, double contrast,
             double gloss = 0) {
  Material m;
  m.color_rgb = std::move(rgb);
  m.texture = std::move(texture);
  m.texture_scale_m = scale;
  m.texture_contrast = contrast;
  m.gloss = gloss;
  return m;
}

Wall MakeWall(std::vector<Point2> pts) {
  Wall w;
  w.points = std::move(pts);
  return w;
}

}  // namespace

World MakeOfficeWorld() {
  World w;
  w.name = "office";
  w.floor = Mat({150, 142, 128}, "speckle", 0.3, 0.10, 0.25);
  // Outer walls: 20 m x 15 m.
  w.walls.push_back(MakeWall({{0, 0}, {20, 0}, {20, 15}, {0, 15}, {0, 0}}));
  // Corridor along x between y = 6.5 and y = 8.5; doors 0.9 m wide.
  w.walls.push_back(MakeWall({{0, 6.5}, {4.0, 6.5}}));
  w.walls.push_back(MakeWall({{4.9, 6.5}, {14.0, 6.5}}));
  w.walls.push_back(MakeWall({{14.9, 6.5}, {20, 6.5}}));
  w.walls.push_back(MakeWall({{0, 8.5}, {6.0, 8.5}}));
  w.walls.push_back(MakeWall({{6.9, 8.5}, {15.0, 8.5}}));
  w.walls.push_back(MakeWall({{15.9, 8.5}, {20, 8.5}}));
  // Room dividers.
  w.walls.push_back(MakeWall({{10, 0}, {10, 6.45}}));
  w.walls.push_back(MakeWall({{10, 8.55}, {10, 15}}));
  // A darker wall colour in the south-east room, to vary the contrast.
  w.walls.back().material.color_rgb = {205, 215, 225};

  auto box = [&](Pose2 pose, double sx, double sy, double h, std::vector<int> rgb) {
    Box b;
    b.pose = pose;
    b.size_x_m = sx;
    b.size_y_m = sy;
    b.height_m = h;
    b.material = Mat(std::move(rgb), "plain", 0.3, 0.05);
    w.boxes.push_back(b);
  };
  // South-west room: cabinets and a bin.
  box({1.0, 0.5, 0}, 1.6, 0.5, 1.9, {110, 75, 45});
  box({8.5, 3.0, kPi / 2}, 1.2, 0.6, 0.75, {80, 80, 90});
  box({6.0, 4.5, 0.3}, 0.6, 0.6, 0.45, {40, 120, 60});
  // South-east room: shelves and boxes.
  box({18.0, 0.4, 0}, 2.0, 0.4, 1.8, {140, 100, 60});
  box({12.5, 2.0, 0}, 0.8, 0.8, 0.6, {170, 140, 90});
  // North-east room: desks as boxes.
  box({17.5, 13.5, 0}, 1.6, 0.8, 0.75, {100, 60, 40});
  box({12.0, 10.0, 0.2}, 0.5, 0.5, 0.9, {60, 60, 160});
  // Corridor: a bench against the wall.
  box({12.0, 8.25, 0}, 1.5, 0.3, 0.45, {90, 50, 50});

  Cylinder pillar;
  pillar.center = {15.0, 3.5};
  pillar.radius_m = 0.25;
  pillar.height_m = 2.5;
  pillar.material = Mat({205, 200, 190}, "plain", 0.3, 0.03);
  w.cylinders.push_back(pillar);
  Cylinder bin;
  bin.center = {3.0, 9.3};
  bin.radius_m = 0.18;
  bin.height_m = 0.5;
  bin.material = Mat({30, 30, 35}, "plain", 0.3, 0.03);
  w.cylinders.push_back(bin);

  Table table;
  table.pose = {4.0, 12.0, 0.0};
  w.tables.push_back(table);
  Table table2;
  table2.pose = {15.0, 11.0, kPi / 2};
  table2.size_x_m = 1.2;
  table2.size_y_m = 0.7;
  w.tables.push_back(table2);

  Person person;
  person.waypoints = {{3.0, 6.95}, {17.0, 6.95}, {17.0, 8.05}, {3.0, 8.05}};
  person.speed_mps = 0.7;
  person.start_offset_m = 12.0;
  w.people.push_back(person);

  w.lighting.ambient = 0.55;
  for (double x : {4.0, 10.0, 16.0}) {
    w.lighting.lights.push_back(
        {.position = {x, 7.5}, .height_m = 2.4, .intensity = 0.35, .falloff_m = 3.0});
  }
  for (Point2 p : {Point2{5, 3}, Point2{15, 3}, Point2{5, 12}, Point2{15, 12}}) {
    w.lighting.lights.push_back(
        {.position = p, .height_m = 2.4, .intensity = 0.45, .falloff_m = 4.0});
  }

  w.start = {1.5, 7.5, 0.0};
  w.goals = {{"corridor_end", {18.5, 7.5}},
             {"room_sw", {3.0, 3.5}},
             {"room_se", {17.0, 3.0}},
             {"room_nw", {2.0, 12.5}},
             {"room_ne", {13.0, 13.0}}};
  w.bounds_min = {-1, -1};
  w.bounds_max = {21, 16};
  return w;
}

World WorldFromGrid(mapping::OccupancyGrid grid, const RosMapWorldOptions& options,
                    const std::string& name) {
  World w;
  w.name = name;
  w.floor = Mat({150, 142, 128}, "speckle", 0.3, 0.10, 0.2);
  const auto& g = grid.geometry();
  w.bounds_min = g.origin;
  w.bounds_max = g.origin + Point2{g.width_m(), g.height_m()};
  if (options.start) {
    w.start = *options.start;
  } else {
    // Free cell farthest from occupied (and unknown) cells: a multi-source BFS in cells.
    const int W = g.width, H = g.height;
    std::vector<int> dist(static_cast<std::size_t>(W) * H, -1);
    std::queue<int> q;
    for (int i = 0; i < W * H; ++i) {
      if (grid.cells()[i] != mapping::CellState::kFree) {
        dist[i] = 0;
        q.push(i);
      }
    }
    int best = -1;
    while (!q.empty()) {
      const int i = q.front();
      q.pop();
      best = i;
      const int x = i % W, y = i / W;
      const int nb[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
      for (auto& d : nb) {
        const int nx = x + d[0], ny = y + d[1];
        if (nx < 0 || ny < 0 || nx >= W || ny >= H) continue;
        const int j = ny * W + nx;
        if (dist[j] >= 0) continue;
        dist[j] = dist[i] + 1;
        q.push(j);
      }
    }
    if (best >= 0 && dist[best] > 0) {
      const Point2 c = g.CellCenter({best % W, best / W});
      w.start = {c.x, c.y, 0.0};
    } else {
      w.start = {(w.bounds_min.x + w.bounds_max.x) / 2, (w.bounds_min.y + w.bounds_max.y) / 2, 0};
    }
  }
  GridWalls walls;
  walls.grid = std::move(grid);
  walls.height_m = options.wall_height_m;
  walls.material = Mat({215, 212, 200}, "plain", 0.3, 0.03);
  walls.solid_unknown = options.solid_unknown;
  w.grid_walls = std::move(walls);
  w.lighting.ambient = 0.8;
  return w;
}

namespace {

// The world's `crowd` added to its people (and cleared: the world then holds them).
Expected<void> ExpandCrowd(World& w) {
  if (!w.crowd) return {};
  const CrowdOptions crowd = *w.crowd;
  w.crowd.reset();
  return AddCrowd(w, crowd);
}

}  // namespace

Expected<World> ParseWorldYaml(const std::string& text, const std::string& source) {
  auto node = config::ParseYaml(text, source);
  if (!node) return tl::unexpected(node.error());
  World w;
  w.name = std::filesystem::path(source).stem().string();
  if (auto ok = config::DecodeYaml(*node, w, source); !ok) return tl::unexpected(ok.error());
  FillDefaultBounds(w);
  if (auto ok = CheckWorldExtent(w); !ok) return tl::unexpected(Annotate(ok.error(), source));
  if (auto ok = ExpandCrowd(w); !ok) return tl::unexpected(Annotate(ok.error(), source));
  return w;
}

std::string WorldToYaml(const World& world) { return config::DumpYaml(world); }

Expected<World> LoadWorld(const std::string& name_or_path, const RosMapWorldOptions& map_options) {
  if (name_or_path == "office" || name_or_path == "builtin:office") {
    World w = MakeOfficeWorld();
    if (map_options.start) w.start = *map_options.start;
    return w;
  }
  if (!std::filesystem::exists(name_or_path)) {
    return MakeError(ErrorCode::kNotFound, "world '{}': no such file (built-in worlds: office)",
                     name_or_path);
  }
  auto node = config::LoadYamlFile(name_or_path);
  if (!node) return tl::unexpected(node.error());
  if (node->IsMap() && (*node)["image"].IsDefined()) {
    auto grid = mapping::LoadRosMap(name_or_path);
    if (!grid) return tl::unexpected(grid.error());
    World w = WorldFromGrid(std::move(*grid), map_options,
                            std::filesystem::path(name_or_path).stem().string());
    if (auto ok = CheckWorldExtent(w); !ok) {
      return tl::unexpected(Annotate(ok.error(), name_or_path));
    }
    return w;
  }
  World w;
  w.name = std::filesystem::path(name_or_path).stem().string();
  if (auto ok = config::DecodeYaml(*node, w, name_or_path); !ok) return tl::unexpected(ok.error());
  FillDefaultBounds(w);
  if (auto ok = CheckWorldExtent(w); !ok) {
    return tl::unexpected(Annotate(ok.error(), name_or_path));
  }
  if (map_options.start) w.start = *map_options.start;
  if (auto ok = ExpandCrowd(w); !ok) return tl::unexpected(Annotate(ok.error(), name_or_path));
  return w;
}

mapping::OccupancyGrid RasterizeWorld(const World& world, double resolution_m) {
  FLOORNAV_CHECK(resolution_m > 0);
  World w = world;
  FillDefaultBounds(w);
  mapping::GridGeometry geo;
  geo.resolution_m = resolution_m;
  geo.origin = w.bounds_min;
  // A world within CheckWorldExtent at a sane resolution fits: anything else is a caller's bug.
  auto cells = [&](double extent_m, const char* field) {
    auto n = CheckedToInt(std::ceil(extent_m / resolution_m), field, limits::kMaxMapSideCells);
    FLOORNAV_CHECK(n.has_value());
    return *n;
  };
  geo.width = cells(w.bounds_max.x - w.bounds_min.x, "rasterised world width");
  geo.height = cells(w.bounds_max.y - w.bounds_min.y, "rasterised world height");
  FLOORNAV_CHECK(static_cast<std::size_t>(geo.width) * static_cast<std::size_t>(geo.height) <=
                 limits::kMaxMapCells);
  mapping::OccupancyGrid grid(geo, mapping::CellState::kFree);
  const internal::Scene scene = internal::BuildScene(w);
  auto cell_poly = [&](int x, int y) {
    const Point2 o = geo.origin + Point2{x * resolution_m, y * resolution_m};
    return std::vector<Point2>{o, o + Point2{resolution_m, 0},
                               o + Point2{resolution_m, resolution_m}, o + Point2{0, resolution_m}};
  };
  auto range = [&](Point2 lo, Point2 hi, auto&& f) {
    const mapping::CellIndex a = geo.CellAt(lo), b = geo.CellAt(hi);
    for (int y = std::max(0, a.y); y <= std::min(geo.height - 1, b.y); ++y)
      for (int x = std::max(0, a.x); x <= std::min(geo.width - 1, b.x); ++x) f(x, y);
  };
  for (const auto& p : scene.prisms) {
    if (p.zmin > 0.05) continue;  // table tops do not stand on the floor
    range(p.lo, p.hi, [&](int x, int y) {
      if (internal::ConvexOverlap(p.poly, cell_poly(x, y)))
        grid.set(x, y, mapping::CellState::kOccupied);
    });
  }
  for (const auto& c : scene.circles) {
    if (c.zmin > 0.05) continue;
    range(c.c - Point2{c.r, c.r}, c.c + Point2{c.r, c.r}, [&](int x, int y) {
      if (internal::ConvexCircleOverlap(cell_poly(x, y), c.c, c.r))
        grid.set(x, y, mapping::CellState::kOccupied);
    });
  }
  return grid;
}

}  // namespace floornav::sim
