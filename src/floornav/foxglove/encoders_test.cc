#include "floornav/foxglove/encoders.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "floornav/foxglove/schemas.h"
#include "floornav/nav/explorer.h"
#include "floornav/sim/camera_model.h"

namespace floornav::foxglove {
namespace {

using nlohmann::json;

// A small JSON Schema check (the subset schemas.h uses): types, required keys, no unknown keys.
void ExpectMatches(const json& value, const json& schema, const std::string& where) {
  const std::string type = schema.value("type", "");
  if (type == "object") {
    ASSERT_TRUE(value.is_object()) << where;
    for (const auto& key : schema["required"]) {
      EXPECT_TRUE(value.contains(key.get<std::string>())) << where << "." << key;
    }
    for (const auto& [key, v] : value.items()) {
      ASSERT_TRUE(schema["properties"].contains(key)) << where << ": unknown key " << key;
      ExpectMatches(v, schema["properties"][key], where + "." + key);
    }
  } else if (type == "array") {
    ASSERT_TRUE(value.is_array()) << where;
    for (std::size_t i = 0; i < value.size(); ++i) {
      ExpectMatches(value[i], schema["items"], where + "[" + std::to_string(i) + "]");
    }
  } else if (type == "number") {
    EXPECT_TRUE(value.is_number()) << where;
  } else if (type == "integer") {
    EXPECT_TRUE(value.is_number_integer()) << where;
  } else if (type == "string") {
    EXPECT_TRUE(value.is_string()) << where;
  } else if (type == "boolean") {
    EXPECT_TRUE(value.is_boolean()) << where;
  }
}

void ExpectValid(std::string_view schema_name, const std::string& message) {
  const json schema = json::parse(JsonSchema(schema_name));
  ExpectMatches(json::parse(message), schema, std::string(schema_name));
}

std::string DecodeBase64(const std::string& s) {
  std::string out;
  int bits = 0, value = 0;
  for (char c : s) {
    const auto* p =
        std::strchr("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/", c);
    if (c == '=' || p == nullptr) break;
    value =
        (value << 6) |
        static_cast<int>(p - "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/");
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((value >> bits) & 0xFF));
    }
  }
  return out;
}

TEST(Base64, MatchesRfc4648Vectors) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  // Every byte value, at every length's remainder, decodes back.
  std::string all;
  for (int i = 0; i < 256 * 3 + 2; ++i) all.push_back(static_cast<char>((i * 97 + 13) % 256));
  for (std::size_t n : {all.size() - 2, all.size() - 1, all.size()}) {
    const std::string bytes = all.substr(0, n);
    EXPECT_EQ(DecodeBase64(Base64(bytes)), bytes) << n;
    EXPECT_EQ(Base64(bytes).size(), (n + 2) / 3 * 4);
  }
}

TEST(EncodeCompressedImage, SplicesTheDataWhateverTheFrameIdHolds) {
  const std::string bytes("\x00\xff\x10png", 6);
  const std::string tricky = "cam\"data\":\"\"era";  // the splice's pattern inside a string
  const json j = json::parse(EncodeCompressedImage(bytes, tricky, 2.5, "png"));
  EXPECT_EQ(j["frame_id"], tricky);
  EXPECT_EQ(j["format"], "png");
  EXPECT_EQ(DecodeBase64(j["data"]), bytes);
  EXPECT_EQ(j["timestamp"]["sec"], 2);
}

TEST(EncodeMaskPng, IsLosslessOneBitWhiteWhereSet) {
  cv::Mat mask(40, 60, CV_8UC1, cv::Scalar(0));
  cv::circle(mask, {30, 20}, 12, cv::Scalar(1), -1);  // any non-zero value is set
  mask.at<std::uint8_t>(0, 0) = 200;
  auto png = EncodeMaskPng(mask);
  ASSERT_TRUE(png) << png.error().ToString();
  const cv::Mat decoded =
      cv::imdecode(std::vector<uchar>(png->begin(), png->end()), cv::IMREAD_GRAYSCALE);
  ASSERT_EQ(decoded.size(), mask.size());
  cv::Mat expected;
  cv::compare(mask, 0, expected, cv::CMP_GT);
  EXPECT_EQ(cv::norm(decoded, expected, cv::NORM_INF), 0);
  EXPECT_FALSE(EncodeMaskPng(cv::Mat()));
  EXPECT_FALSE(EncodeMaskPng(cv::Mat(4, 4, CV_8UC3)));
}

TEST(EncodeGrid, CellsInRowOrderFromTheOrigin) {
  mapping::GridGeometry g;
  g.width = 3;
  g.height = 2;
  g.resolution_m = 0.5;
  g.origin = {-1.0, 2.0};
  mapping::OccupancyGrid grid(g);
  grid.set(0, 0, mapping::CellState::kFree);
  grid.set(2, 1, mapping::CellState::kOccupied);
  const std::string msg = EncodeGrid(grid, 12.25);
  ExpectValid(kGrid, msg);
  const json j = json::parse(msg);
  EXPECT_EQ(j["timestamp"]["sec"], 12);
  EXPECT_EQ(j["timestamp"]["nsec"], 250000000);
  EXPECT_EQ(j["column_count"], 3);
  EXPECT_EQ(j["pose"]["position"]["x"], -1.0);
  EXPECT_EQ(j["cell_size"]["x"], 0.5);
  const std::string data = DecodeBase64(j["data"]);
  ASSERT_EQ(data.size(), 6u);
  EXPECT_EQ(data[0], 0);
  EXPECT_EQ(data[1], 50);
  EXPECT_EQ(data[5], 100);
}

TEST(CameraInBase, RecoversTheSimulatedMount) {
  sim::SimCameraOptions options;
  const camera::FloorCamera cam = sim::TrueFloorCamera(options);
  auto T = CameraInBase(cam, sim::CameraMatrix(options.intrinsics));
  ASSERT_TRUE(T) << T.error().ToString();
  EXPECT_LT((T->translation - sim::CameraCenterInBase(options.mount)).norm(), 1e-6);
  const Eigen::Matrix3d R = T->rotation.toRotationMatrix();
  EXPECT_LT((R - sim::R_base_camera(options.mount)).norm(), 1e-6);
  ExpectValid(kFrameTransform, EncodeFrameTransform("base_link", "camera", *T, 1.0));
}

TEST(EncodeSonar, EchoesLandInTheirBearingBins) {
  std::vector<robot::SonarTransducer> layout(2);
  layout[0].T_base_sonar = {0.1, 0.0, 0.0};       // straight ahead
  layout[1].T_base_sonar = {0.0, 0.1, M_PI / 2};  // to the left
  robot::SonarScan scan;
  scan.ranges_m = {1.0, scan.max_range_m};  // the left one heard nothing
  const std::string msg = EncodeSonar(scan, layout, 3.0, 360);
  ExpectValid(kLaserScan, msg);
  const json j = json::parse(msg);
  const auto ranges = j["ranges"].get<std::vector<double>>();
  ASSERT_EQ(ranges.size(), 360u);
  EXPECT_NEAR(ranges[180], 1.1, 1e-9);  // bearing 0 is the bin starting at 0
  EXPECT_EQ(ranges[270], 0.0);
  int nonzero = 0;
  for (double r : ranges) nonzero += r != 0.0;
  EXPECT_EQ(nonzero, 1);
}

TEST(Encoders, EveryMessageMatchesItsSchema) {
  ExpectValid(kCameraCalibration,
              EncodeCameraCalibration(768, 512, sim::CameraMatrix({}), {}, "camera", 1.0));
  cv::Mat image(64, 96, CV_8UC3, cv::Scalar(10, 120, 200));
  auto jpeg = EncodeJpeg(image, 80);
  ASSERT_TRUE(jpeg);
  EXPECT_FALSE(
      cv::imdecode(std::vector<uchar>(jpeg->begin(), jpeg->end()), cv::IMREAD_COLOR).empty());
  ExpectValid(kCompressedImage, EncodeCompressedImage(*jpeg, "camera", 1.0));
  EXPECT_FALSE(EncodeJpeg(cv::Mat(), 80));
  EXPECT_FALSE(EncodeJpeg(image, 0));
  ExpectValid(kSceneUpdate, EncodePolyline("plan", {{0, 0}, {1, 1}}, {0, 1, 0, 1}, 0.05, 1.0));
  ExpectValid(kSceneUpdate, EncodePolyline("plan", {}, {0, 1, 0, 1}, 0.05, 1.0));
  ExpectValid(kSceneUpdate, EncodeVisibilityGraph({{{0, 0}, {1, 0}}}, 1.0));
  planning::CSpaceGrid cspace;
  cspace.geometry.width = 4;
  cspace.geometry.height = 1;
  cspace.geometry.resolution_m = 0.1;
  cspace.blocked = cv::Mat(1, 4, CV_8UC1, cv::Scalar(0));
  cspace.blocked.at<std::uint8_t>(0, 1) = 1;
  cspace.blocked.at<std::uint8_t>(0, 2) = 1;
  const std::string grown = EncodeGrownObstacles(cspace, 1.0);
  ExpectValid(kSceneUpdate, grown);
  const json cubes = json::parse(grown)["entities"][0]["cubes"];
  ASSERT_EQ(cubes.size(), 1u);  // one run of two cells
  EXPECT_NEAR(cubes[0]["size"]["x"].get<double>(), 0.2, 1e-12);
  EXPECT_NEAR(cubes[0]["pose"]["position"]["x"].get<double>(), 0.2, 1e-12);
  ExpectValid(kLog, EncodeLog(LogLevel::kInfo, "goto: 3 m left", "navigator", 1.0));
}

TEST(EncodeExploration, DrawsTheFrontiersTheViewAndItsFootprint) {
  nav::ExplorePicture pic;
  pic.cell_m = 0.05;
  nav::PictureFrontier open, dropped;
  open.cells = {{1.0, 2.0}, {1.05, 2.0}};
  dropped.cells = {{3.0, 0.0}};
  dropped.fate = nav::FrontierFate::kDropped;
  pic.frontiers = {open, dropped};
  pic.unreachable = {{4.0, 4.0}};
  pic.view = nav::ExploreView{Pose2{0.5, 2.0, 0.0}, 1.0, 1.0, 0.5};
  pic.view_outline = {{1.1, 2.5}, {1.1, 1.5}, {3.5, 2.0}};
  const std::string message = EncodeExploration(&pic, 1.0);
  ExpectValid(kSceneUpdate, message);
  const json e = json::parse(message)["entities"][0];
  EXPECT_EQ(e["id"], "exploration");
  ASSERT_EQ(e["cubes"].size(), 4u);  // two open cells, one given up, one unreachable viewpoint
  EXPECT_NEAR(e["cubes"][0]["size"]["x"].get<double>(), 0.05, 1e-12);
  EXPECT_NEAR(e["cubes"][0]["color"]["a"].get<double>(), 1.0, 1e-12);  // open: opaque
  EXPECT_LT(e["cubes"][2]["color"]["a"].get<double>(), 0.5);           // given up: faint
  ASSERT_EQ(e["spheres"].size(), 1u);
  EXPECT_NEAR(e["spheres"][0]["pose"]["position"]["x"].get<double>(), 0.5, 1e-12);
  ASSERT_EQ(e["lines"].size(), 2u);                               // the heading, the footprint
  EXPECT_GT(e["lines"][0]["points"][1]["x"].get<double>(), 0.5);  // ahead along +x
  EXPECT_EQ(e["lines"][1]["type"], 1);                            // a loop
  // No picture: the entity is sent empty, which clears it.
  const json cleared = json::parse(EncodeExploration(nullptr, 2.0))["entities"][0];
  EXPECT_TRUE(cleared["cubes"].empty());
  EXPECT_TRUE(cleared["spheres"].empty());
}

TEST(DecodeGoal, ReadsAPoseInTheMapFrame) {
  const double yaw = 0.7;
  const json goal = {
      {"timestamp", {{"sec", 1}, {"nsec", 0}}},
      {"frame_id", "map"},
      {"pose",
       {{"position", {{"x", 2.5}, {"y", -1.0}, {"z", 0.0}}},
        {"orientation",
         {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(yaw / 2)}, {"w", std::cos(yaw / 2)}}}}}};
  ExpectValid(kPoseInFrame, goal.dump());
  auto pose = DecodeGoal(goal.dump());
  ASSERT_TRUE(pose) << pose.error().ToString();
  EXPECT_DOUBLE_EQ(pose->x, 2.5);
  EXPECT_DOUBLE_EQ(pose->y, -1.0);
  EXPECT_NEAR(pose->yaw_rad, yaw, 1e-12);
  EXPECT_FALSE(DecodeGoal("not json"));
  EXPECT_FALSE(DecodeGoal(R"({"frame_id":"odom","pose":{"position":{"x":1,"y":2,"z":0}}})"));
  EXPECT_FALSE(DecodeGoal(R"({"frame_id":"map","pose":{"position":{"x":"a","y":2}}})"));
  EXPECT_FALSE(DecodeGoal(R"([1,2])"));
  // A frame_id that is not a string is a parse error, not an exception.
  const auto numeric_frame = DecodeGoal(R"({"frame_id":5,"pose":{"position":{"x":1,"y":2}}})");
  ASSERT_FALSE(numeric_frame);
  EXPECT_EQ(numeric_frame.error().code, ErrorCode::kParse);
}

}  // namespace
}  // namespace floornav::foxglove
