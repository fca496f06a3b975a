#include "floornav/camera/camera_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <filesystem>
#include <fstream>

#include "floornav/camera/testing/synthetic_floor.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::camera {
namespace {

using ::testing::HasSubstr;

// A plausible camera: 0.6 m high, pitched down 35 deg, 768x512.
CameraFile SampleFile() {
  const Eigen::Matrix3d H = testing::TrueHImageBase(testing::SyntheticMount{});
  CameraFile file;
  auto cam = MakeFloorCamera(768, 512, H, Pose2{0.3, -0.05, 0.1});
  EXPECT_TRUE(cam.has_value());
  file.camera = *cam;
  file.target = TargetDescription::Square(0.21);
  file.has_floor_to_base = true;
  file.phase1 = Phase1Summary{6, 0.4, 1.1, 0.08, 0.2};
  file.phase2 = Phase2Summary{6, 0.7, 1.5, 35.0, 0.01, 0.3, 0.4};
  file.date = "2026-12-13T23:00:00Z";
  return file;
}

TEST(CameraFileTest, SaveThenLoadKeepsEveryField) {
  floornav::testing::TempDir dir;
  CameraFile file = SampleFile();
  file.camera.lens = LensModel{};
  file.camera.lens->K << 500, 0, 380, 0, 505, 250, 0, 0, 1;
  file.camera.lens->distortion = {0.1, -0.2, 0.001, 0.002, 0.05};
  ASSERT_TRUE(SaveCameraFile(dir.File("camera.yaml"), file).has_value());
  auto loaded = LoadCameraFile(dir.File("camera.yaml"));
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  EXPECT_EQ(loaded->camera.width_px, 768);
  EXPECT_EQ(loaded->camera.height_px, 512);
  EXPECT_LT((loaded->camera.H_image_floor - file.camera.H_image_floor).norm(), 1e-12);
  EXPECT_EQ(loaded->camera.T_base_floor, file.camera.T_base_floor);
  EXPECT_TRUE(loaded->has_floor_to_base);
  ASSERT_TRUE(loaded->phase2.has_value());
  EXPECT_EQ(loaded->phase2->views, 6);
  EXPECT_DOUBLE_EQ(loaded->phase1->segment_rms_mm, 0.4);
  ASSERT_TRUE(loaded->camera.lens.has_value());
  EXPECT_EQ(loaded->camera.lens->K(1, 2), 250);
  EXPECT_EQ(loaded->camera.lens->distortion.size(), 5u);
  EXPECT_EQ(loaded->date, file.date);
}

TEST(CameraFileTest, FloorOnlyFileHasNoFloorToBase) {
  CameraFile file = SampleFile();
  file.has_floor_to_base = false;
  file.phase2.reset();
  file.camera.T_base_floor = {};
  auto loaded = CameraFileFromYaml(CameraFileToYaml(file), "floor.yaml");
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  EXPECT_FALSE(loaded->has_floor_to_base);
  EXPECT_FALSE(loaded->phase2.has_value());
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

std::string KeyLine(const std::string& text, const std::string& key) {
  const auto pos = text.find(key + ":");
  const auto end = text.find('\n', pos);
  return text.substr(pos, end - pos);
}

TEST(CameraFileTest, SingularHomographyIsRejectedWithItsName) {
  const std::string text = CameraFileToYaml(SampleFile());
  const std::string bad =
      Replace(text, KeyLine(text, "H_image_floor"), "H_image_floor: [1, 2, 3, 2, 4, 6, 0, 0, 1]");
  auto loaded = CameraFileFromYaml(bad, "camera.yaml");
  ASSERT_FALSE(loaded.has_value());
  EXPECT_THAT(loaded.error().message, HasSubstr("camera.yaml"));
  EXPECT_THAT(loaded.error().message, HasSubstr("singular"));
}

TEST(CameraFileTest, InconsistentInverseIsRejected) {
  const std::string text = CameraFileToYaml(SampleFile());
  const std::string bad =
      Replace(text, KeyLine(text, "H_floor_image"), "H_floor_image: [1, 0, 0, 0, 1, 0, 0, 0, 1]");
  auto loaded = CameraFileFromYaml(bad, "camera.yaml");
  ASSERT_FALSE(loaded.has_value());
  EXPECT_THAT(loaded.error().message, HasSubstr("not the inverse"));
}

TEST(CameraFileTest, NonFiniteMissingAndUnknownKeysAreNamed) {
  const std::string text = CameraFileToYaml(SampleFile());
  auto nan = CameraFileFromYaml(Replace(text, KeyLine(text, "image_width"), "image_width: .nan"),
                                "camera.yaml");
  ASSERT_FALSE(nan.has_value());
  EXPECT_THAT(nan.error().message, HasSubstr("image_width"));
  auto missing = CameraFileFromYaml(Replace(text, KeyLine(text, "H_floor_image"), ""), "c.yaml");
  ASSERT_FALSE(missing.has_value());
  EXPECT_THAT(missing.error().message, HasSubstr("missing key 'H_floor_image'"));
  auto unknown = CameraFileFromYaml(text + "image_wdith: 3\n", "c.yaml");
  ASSERT_FALSE(unknown.has_value());
  EXPECT_THAT(unknown.error().message, HasSubstr("unknown key 'image_wdith'"));
  auto negative = CameraFileFromYaml(
      Replace(text, KeyLine(text, "image_height"), "image_height: -5"), "c.yaml");
  ASSERT_FALSE(negative.has_value());
  EXPECT_THAT(negative.error().message, HasSubstr("positive"));
}

TEST(CameraFileTest, HorizonInsideTheBottomRegionIsRejected) {
  CameraFile file = SampleFile();
  // An upside-down camera pitched 10 deg: the sky is at the bottom of the image.
  Eigen::Matrix3d flip;
  flip << 1, 0, 0, 0, -1, 511, 0, 0, 1;
  file.camera.H_image_floor =
      flip * testing::TrueHImageBase(testing::SyntheticMount{.pitch_deg = 10});
  file.camera.H_floor_image = file.camera.H_image_floor.inverse();
  auto loaded = CameraFileFromYaml(CameraFileToYaml(file), "camera.yaml");
  ASSERT_FALSE(loaded.has_value());
  EXPECT_THAT(loaded.error().message, HasSubstr("horizon"));
}

TEST(CameraFileTest, SaveRefusesAnInvalidFileAndLeavesNothingBehind) {
  floornav::testing::TempDir dir;
  CameraFile file = SampleFile();
  file.camera.width_px = 0;
  auto saved = SaveCameraFile(dir.File("camera.yaml"), file);
  ASSERT_FALSE(saved.has_value());
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(IntrinsicsTest, ReadsRosOstYaml) {
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("ost.yaml")) << R"(image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [535.9, 0, 342.3, 0, 535.9, 235.6, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.26, -0.04, 0.0, 0.0, 0.5]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
)";
  auto in = LoadIntrinsics(dir.File("ost.yaml"));
  ASSERT_TRUE(in.has_value()) << in.error().message;
  EXPECT_EQ(in->width_px, 640);
  EXPECT_DOUBLE_EQ(in->lens.K(0, 2), 342.3);
  EXPECT_EQ(in->lens.distortion.size(), 5u);
}

TEST(IntrinsicsTest, ReadsOpenCvFileStorageFromTheSharedData) {
  FLOORNAV_REQUIRE_DATA("vision/opencv-chessboards/left_intrinsics.yml");
  auto in =
      LoadIntrinsics(floornav::testing::DataPath("vision/opencv-chessboards/left_intrinsics.yml"));
  ASSERT_TRUE(in.has_value()) << in.error().message;
  EXPECT_NEAR(in->lens.K(0, 0), 535.9, 0.1);
  EXPECT_EQ(in->width_px, 640);
  FLOORNAV_REQUIRE_DATA("vision/floor-chessboards/birdseye/intrinsics.xml");
  auto xml = LoadIntrinsics(
      floornav::testing::DataPath("vision/floor-chessboards/birdseye/intrinsics.xml"));
  ASSERT_TRUE(xml.has_value()) << xml.error().message;
  EXPECT_EQ(xml->width_px, 1600);
  EXPECT_NEAR(xml->lens.distortion[4], 4.23, 0.01);
}

TEST(IntrinsicsTest, AnXmlFileMustOpenWithOpenCvsProlog) {
  const std::string body =
      "\n<opencv_storage>\n<camera_matrix type_id=\"opencv-matrix\"><rows>3</rows><cols>3</cols>"
      "<dt>d</dt><data>500 0 320 0 500 240 0 0 1</data></camera_matrix>\n</opencv_storage>\n";
  for (const char* prolog :
       {"<?xml version=\"1.0\"?>", "<?xml version=\"1.0\" encoding=\"UTF-8\"?>"}) {
    auto in = ParseIntrinsics(prolog + body, "cam.xml");
    ASSERT_TRUE(in.has_value()) << prolog << ": " << in.error().message;
    EXPECT_NEAR(in->lens.K(0, 2), 320.0, 1e-12);
  }
  // A malformed prolog (OpenCV's parser reads through a null pointer on this one).
  for (const char* prolog : {"<?xml vem=", "<?xml version=\"1.0\" encoding=\"\"?>", "<?xml"}) {
    auto in = ParseIntrinsics(prolog + body, "cam.xml");
    ASSERT_FALSE(in.has_value()) << prolog;
    EXPECT_THAT(in.error().message, HasSubstr("cam.xml: an OpenCV XML file must begin with"));
  }
}

TEST(IntrinsicsTest, MissingCameraMatrixIsAParseError) {
  floornav::testing::TempDir dir;
  std::ofstream(dir.File("bad.yaml")) << "image_width: 640\n";
  auto in = LoadIntrinsics(dir.File("bad.yaml"));
  ASSERT_FALSE(in.has_value());
  EXPECT_THAT(in.error().message, HasSubstr("camera_matrix"));
  EXPECT_FALSE(LoadIntrinsics(dir.File("none.yaml")).has_value());
}

}  // namespace
}  // namespace floornav::camera
