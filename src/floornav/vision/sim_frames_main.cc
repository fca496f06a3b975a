// floornav_sim_frames: randomized simulator frames with exact floor masks, the synthetic half
// of the learned segmenter's training data (train/floor_segmenter/README.md).
//
//   floornav_sim_frames --world office --world maps/x.yaml --seed 1 --frames 500 --out DIR
//
// Per frame, from the seed: one of the worlds; floor, wall and object materials (texture kind,
// colour, scale, contrast, gloss); clutter in front of the robot (boxes, pillars, tables with
// thin legs, standing people), some of it touching the bottom of the frame; ambient and point
// lights; camera height 0.3-1.5 m, pitch 15-60 degrees, focal length, lens distortion,
// exposure, blur and noise. Writes DIR/NNNNN.png (BGR) and DIR/NNNNN_mask.png (255 floor).
// `--plain` renders the worlds as the navigator sees them instead: their own materials, people
// and lights, no clutter, the robot's default camera (sim::SimCameraOptions) at a random free
// pose, only the sensor noise's seed drawn.
// What the renderer cannot do is not randomized: rugs, painted lines, cables, bags, chairs,
// cast shadows, mirror-like reflections, textured walls beyond its five texture kinds.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>
#include <vector>

#include "floornav/mapping/occupancy_grid.h"
#include "floornav/sim/renderer.h"
#include "floornav/sim/world.h"

namespace floornav::vision {
namespace {

using Rng = std::mt19937_64;

double Uniform(Rng& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}
int UniformInt(Rng& rng, int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); }

std::vector<int> RandomColour(Rng& rng, int lo, int hi) {
  // A base grey with a random tint, so most surfaces are muted like real interiors.
  const int grey = UniformInt(rng, lo, hi);
  const int tint = UniformInt(rng, 0, 60);
  std::vector<int> c(3);
  for (int& v : c) v = std::clamp(grey + UniformInt(rng, -tint, tint), 0, 255);
  return c;
}

sim::Material RandomMaterial(Rng& rng, bool floor) {
  static const char* kKinds[] = {"plain", "speckle", "carpet", "tiles", "planks"};
  sim::Material m;
  m.texture = kKinds[UniformInt(rng, floor ? 1 : 0, 4)];
  m.color_rgb = RandomColour(rng, floor ? 40 : 30, floor ? 235 : 245);
  m.texture_scale_m = Uniform(rng, 0.08, 0.8);
  m.texture_contrast = Uniform(rng, 0.0, floor ? 0.35 : 0.2);
  m.grout_rgb = RandomColour(rng, 40, 220);
  m.grout_width_m = Uniform(rng, 0.002, 0.015);
  m.gloss = floor ? (Uniform(rng, 0, 1) < 0.4 ? Uniform(rng, 0.1, 0.9) : 0.0) : 0.0;
  return m;
}

// Clutter `count` objects at random places 0.3-4 m in front of `pose`, within +-35 degrees.
void AddClutter(sim::World& world, const Pose2& pose, int count, Rng& rng) {
  for (int i = 0; i < count; ++i) {
    const double d = Uniform(rng, 0, 1) < 0.35 ? Uniform(rng, 0.35, 1.0) : Uniform(rng, 1.0, 4.0);
    const double a = pose.yaw_rad + Uniform(rng, -0.6, 0.6);
    const Point2 c{pose.x + d * std::cos(a), pose.y + d * std::sin(a)};
    sim::Material mat = RandomMaterial(rng, false);
    switch (UniformInt(rng, 0, 3)) {
      case 0: {
        sim::Box b;
        b.pose = {c.x, c.y, Uniform(rng, -M_PI, M_PI)};
        b.size_x_m = Uniform(rng, 0.1, 0.9);
        b.size_y_m = Uniform(rng, 0.1, 0.9);
        b.height_m = Uniform(rng, 0.05, 1.6);
        b.material = mat;
        world.boxes.push_back(b);
        break;
      }
      case 1: {
        sim::Cylinder cy;
        cy.center = c;
        cy.radius_m = Uniform(rng, 0.02, 0.3);
        cy.height_m = Uniform(rng, 0.1, 2.5);
        cy.material = mat;
        world.cylinders.push_back(cy);
        break;
      }
      case 2: {
        sim::Table t;
        t.pose = {c.x, c.y, Uniform(rng, -M_PI, M_PI)};
        t.size_x_m = Uniform(rng, 0.4, 1.6);
        t.size_y_m = Uniform(rng, 0.4, 0.9);
        t.height_m = Uniform(rng, 0.4, 0.9);
        t.leg_radius_m = Uniform(rng, 0.01, 0.04);
        t.material = mat;
        world.tables.push_back(t);
        break;
      }
      default: {
        sim::Person p;
        p.waypoints = {c};
        p.radius_m = Uniform(rng, 0.15, 0.28);
        p.height_m = Uniform(rng, 1.0, 1.9);
        p.material = mat;
        world.people.push_back(p);
        break;
      }
    }
  }
}

void RandomizeLook(sim::World& world, const Pose2& pose, Rng& rng) {
  world.floor = RandomMaterial(rng, true);
  const sim::Material wall = RandomMaterial(rng, false);
  for (sim::Wall& w : world.walls) w.material = wall;
  if (world.grid_walls) world.grid_walls->material = wall;
  for (sim::Box& b : world.boxes) b.material = RandomMaterial(rng, false);
  for (sim::Cylinder& c : world.cylinders) c.material = RandomMaterial(rng, false);
  for (sim::Table& t : world.tables) t.material = RandomMaterial(rng, false);
  for (sim::Person& p : world.people) p.material = RandomMaterial(rng, false);
  world.lighting.ambient = Uniform(rng, 0.25, 1.0);
  world.lighting.base_darkening = Uniform(rng, 0.0, 0.6);
  world.lighting.base_darkening_m = Uniform(rng, 0.05, 0.3);
  world.lighting.lights.clear();
  const int lights = UniformInt(rng, 0, 4);
  for (int i = 0; i < lights; ++i) {
    sim::PointLight l;
    l.position = {pose.x + Uniform(rng, -4, 6) * std::cos(pose.yaw_rad),
                  pose.y + Uniform(rng, -4, 6) * std::sin(pose.yaw_rad) + Uniform(rng, -2, 2)};
    l.height_m = Uniform(rng, 2.0, 3.5);
    l.intensity = Uniform(rng, 0.2, 1.0);
    l.falloff_m = Uniform(rng, 2.0, 8.0);
    world.lighting.lights.push_back(l);
  }
}

sim::SimCameraOptions RandomCamera(int width, int height, Rng& rng) {
  sim::SimCameraOptions cam;
  const double hfov = Uniform(rng, 55.0, 80.0) * M_PI / 180.0;
  cam.intrinsics.width_px = width;
  cam.intrinsics.height_px = height;
  cam.intrinsics.fx_px = 0.5 * width / std::tan(0.5 * hfov);
  cam.intrinsics.fy_px = cam.intrinsics.fx_px;
  cam.intrinsics.cx_px = 0.5 * (width - 1);
  cam.intrinsics.cy_px = 0.5 * (height - 1);
  cam.mount.height_m = Uniform(rng, 0.3, 1.5);
  cam.mount.pitch_rad = Uniform(rng, 15.0, 60.0) * M_PI / 180.0;
  if (Uniform(rng, 0, 1) < 0.3) cam.distortion = {Uniform(rng, -0.3, 0.05), 0.0, 0.0, 0.0};
  cam.exposure = Uniform(rng, 0.6, 1.5);
  cam.blur_sigma_px = Uniform(rng, 0.0, 1.2);
  cam.noise_sigma = Uniform(rng, 0.0, 6.0);
  cam.seed = rng();
  return cam;
}

struct Args {
  std::vector<std::string> worlds;
  std::uint64_t seed = 1;
  int frames = 100;
  int width = 384;
  int height = 256;
  bool plain = false;
  std::string out;
};

int Run(const Args& args) {
  std::vector<sim::World> bases;
  std::vector<mapping::OccupancyGrid> grids;
  for (const std::string& name : args.worlds) {
    auto world = sim::LoadWorld(name);
    if (!world) {
      std::fprintf(stderr, "floornav_sim_frames: %s\n", world.error().message.c_str());
      return 1;
    }
    grids.push_back(sim::RasterizeWorld(*world, 0.1));
    bases.push_back(std::move(*world));
  }
  std::filesystem::create_directories(args.out);
  Rng rng(args.seed);
  int written = 0;
  int attempts = 0;
  while (written < args.frames && attempts < 50 * args.frames) {
    ++attempts;
    const std::size_t wi = static_cast<std::size_t>(UniformInt(rng, 0, bases.size() - 1));
    const sim::World& base = bases[wi];
    const Point2 p{Uniform(rng, base.bounds_min.x, base.bounds_max.x),
                   Uniform(rng, base.bounds_min.y, base.bounds_max.y)};
    if (!grids[wi].IsFreeAround(p, 0.35)) continue;
    const Pose2 pose{p.x, p.y, Uniform(rng, -M_PI, M_PI)};
    sim::World world = base;
    sim::SimCameraOptions camera;
    if (args.plain) {
      camera.seed = rng();
    } else {
      RandomizeLook(world, pose, rng);
      AddClutter(world, pose, UniformInt(rng, 0, 6), rng);
      camera = RandomCamera(args.width, args.height, rng);
    }
    const sim::Renderer renderer(world, camera);
    const sim::RenderOutput frame = renderer.Render(pose, Uniform(rng, 0, 100));
    const cv::Mat mask = frame.labels == sim::kLabelFloor;
    if (cv::countNonZero(mask) < static_cast<int>(mask.total() / 30)) continue;
    char stem[32];
    std::snprintf(stem, sizeof stem, "%05d", written);
    const std::filesystem::path dir(args.out);
    if (!cv::imwrite((dir / (std::string(stem) + ".png")).string(), frame.bgr) ||
        !cv::imwrite((dir / (std::string(stem) + "_mask.png")).string(), mask)) {
      std::fprintf(stderr, "floornav_sim_frames: cannot write into %s\n", args.out.c_str());
      return 1;
    }
    ++written;
  }
  std::printf("floornav_sim_frames: %d frames in %s\n", written, args.out.c_str());
  return written == args.frames ? 0 : 1;
}

}  // namespace
}  // namespace floornav::vision

int main(int argc, char** argv) {
  floornav::vision::Args args;
  std::vector<std::string> rest;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--plain") {
      args.plain = true;
    } else {
      rest.push_back(argv[i]);
    }
  }
  for (std::size_t i = 0; i + 1 < rest.size(); i += 2) {
    const std::string& key = rest[i];
    const std::string& value = rest[i + 1];
    if (key == "--world") {
      args.worlds.push_back(value);
    } else if (key == "--seed") {
      args.seed = std::stoull(value);
    } else if (key == "--frames") {
      args.frames = std::stoi(value);
    } else if (key == "--width") {
      args.width = std::stoi(value);
    } else if (key == "--height") {
      args.height = std::stoi(value);
    } else if (key == "--out") {
      args.out = value;
    } else {
      std::fprintf(stderr, "floornav_sim_frames: unknown option %s\n", key.c_str());
      return 2;
    }
  }
  if (args.worlds.empty() || args.out.empty() || rest.size() % 2 != 0) {
    std::fprintf(stderr,
                 "usage: floornav_sim_frames --world NAME [--world NAME...] --out DIR "
                 "[--seed N] [--frames N] [--width PX] [--height PX] [--plain]\n");
    return 2;
  }
  return floornav::vision::Run(args);
}
