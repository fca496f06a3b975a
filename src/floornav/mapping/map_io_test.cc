#include "floornav/mapping/map_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "floornav/core/testing/test_support.h"

namespace floornav::mapping {
namespace {

using ::testing::HasSubstr;

TEST(MapIoTest, SaveThenLoadRoundTripsCellsAndGeometry) {
  testing::TempDir dir;
  OccupancyGrid grid(GridGeometry{7, 5, 0.1, {-1.5, 2.0}});
  grid.set(0, 0, CellState::kOccupied);  // bottom-left
  grid.set(6, 4, CellState::kFree);      // top-right
  grid.set(3, 2, CellState::kFree);
  ASSERT_TRUE(SaveRosMap(grid, dir.File("m.yaml")));
  auto back = LoadRosMap(dir.File("m.yaml"));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->width(), 7);
  EXPECT_EQ(back->height(), 5);
  EXPECT_DOUBLE_EQ(back->resolution_m(), 0.1);
  EXPECT_DOUBLE_EQ(back->geometry().origin.x, -1.5);
  EXPECT_EQ(back->cells(), grid.cells());
}

TEST(MapIoTest, LoadsTheRealWillowGarageMap) {
  FLOORNAV_REQUIRE_DATA("maps/willow_garage/willow-full-0.05.yaml");
  auto grid = LoadRosMap(testing::DataPath("maps/willow_garage/willow-full-0.05.yaml").string());
  ASSERT_TRUE(grid) << grid.error().message;
  EXPECT_GT(grid->width(), 1000);
  EXPECT_GT(grid->height(), 800);
  std::size_t occupied = 0, free = 0;
  for (auto c : grid->cells()) {
    occupied += c == CellState::kOccupied;
    free += c == CellState::kFree;
  }
  EXPECT_GT(occupied, 1000u);
  EXPECT_GT(free, 100000u);
}

TEST(MapIoTest, NonZeroOriginYawIsRefused) {
  testing::TempDir dir;
  OccupancyGrid grid(GridGeometry{2, 2, 0.05, {0, 0}});
  ASSERT_TRUE(SaveRosMap(grid, dir.File("m.yaml")));
  std::ofstream(dir.File("m.yaml")) << "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0.3]\n";
  auto back = LoadRosMap(dir.File("m.yaml"));
  ASSERT_FALSE(back);
  EXPECT_EQ(back.error().code, ErrorCode::kUnsupported);
}

TEST(MapIoTest, MissingImageAndBadResolutionGiveClearErrors) {
  testing::TempDir dir;
  std::ofstream(dir.File("a.yaml")) << "image: none.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n";
  auto missing = LoadRosMap(dir.File("a.yaml"));
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  std::ofstream(dir.File("b.yaml")) << "image: none.pgm\nresolution: -1\norigin: [0, 0, 0]\n";
  auto negative = LoadRosMap(dir.File("b.yaml"));
  ASSERT_FALSE(negative);
  EXPECT_THAT(negative.error().message, HasSubstr("resolution"));
  std::ofstream(dir.File("c.yaml")) << "image: none.pgm\nresolution: .nan\norigin: [0, 0, 0]\n";
  EXPECT_FALSE(LoadRosMap(dir.File("c.yaml")));
}

std::string WriteMap(const testing::TempDir& dir, const std::string& yaml_extra,
                     const std::string& pgm_bytes, const std::string& name = "m") {
  std::ofstream(dir.File(name + ".pgm"), std::ios::binary) << pgm_bytes;
  std::ofstream(dir.File(name + ".yaml"))
      << "image: " << name << ".pgm\nresolution: 0.1\norigin: [1.0, 2.0, 0.0]\n"
      << yaml_extra;
  return dir.File(name + ".yaml");
}

std::string Pgm3x1(std::uint8_t a, std::uint8_t b, std::uint8_t c) {
  return std::string("P5\n3 1\n255\n") + static_cast<char>(a) + static_cast<char>(b) +
         static_cast<char>(c);
}

TEST(MapIoTest, TrinaryThresholdsFollowMapServer) {
  testing::TempDir dir;
  // p = (255 - v) / 255: 0 -> 1.0 occupied, 254 -> 0.004 free, 205 -> 0.196 unknown.
  auto grid = LoadRosMap(WriteMap(dir, "", Pgm3x1(0, 254, 205)));
  ASSERT_TRUE(grid) << grid.error().message;
  EXPECT_EQ(grid->at(0, 0), CellState::kOccupied);
  EXPECT_EQ(grid->at(1, 0), CellState::kFree);
  EXPECT_EQ(grid->at(2, 0), CellState::kUnknown);
}

TEST(MapIoTest, NegateSwapsFreeAndOccupied) {
  testing::TempDir dir;
  auto grid = LoadRosMap(WriteMap(dir, "negate: 1\n", Pgm3x1(0, 254, 128)));
  ASSERT_TRUE(grid) << grid.error().message;
  EXPECT_EQ(grid->at(0, 0), CellState::kFree);
  EXPECT_EQ(grid->at(1, 0), CellState::kOccupied);
  EXPECT_EQ(grid->at(2, 0), CellState::kUnknown);
}

TEST(MapIoTest, RawModeReadsOccupancyPercentages) {
  testing::TempDir dir;
  auto grid = LoadRosMap(WriteMap(dir, "mode: raw\n", Pgm3x1(100, 0, 255)));
  ASSERT_TRUE(grid) << grid.error().message;
  EXPECT_EQ(grid->at(0, 0), CellState::kOccupied);
  EXPECT_EQ(grid->at(1, 0), CellState::kFree);
  EXPECT_EQ(grid->at(2, 0), CellState::kUnknown);
}

TEST(MapIoTest, CustomThresholdsAreHonoured) {
  testing::TempDir dir;
  // 128 -> p = 0.498: occupied with occupied_thresh 0.4.
  auto grid = LoadRosMap(WriteMap(dir, "mode: scale\noccupied_thresh: 0.4\nfree_thresh: 0.1\n",
                                  Pgm3x1(128, 250, 200)));
  ASSERT_TRUE(grid) << grid.error().message;
  EXPECT_EQ(grid->at(0, 0), CellState::kOccupied);
  EXPECT_EQ(grid->at(1, 0), CellState::kFree);
  EXPECT_EQ(grid->at(2, 0), CellState::kUnknown);
}

TEST(MapIoTest, FirstImageRowIsTheTopOfTheMap) {
  testing::TempDir dir;
  const std::string pgm =
      std::string("P5\n1 2\n255\n") + static_cast<char>(0) + static_cast<char>(254);
  auto grid = LoadRosMap(WriteMap(dir, "", pgm));
  ASSERT_TRUE(grid);
  EXPECT_EQ(grid->at(0, 1), CellState::kOccupied);  // top row
  EXPECT_EQ(grid->at(0, 0), CellState::kFree);
  EXPECT_EQ(grid->StateAt(Point2{1.05, 2.15}), CellState::kOccupied);
}

TEST(MapIoTest, AsciiAndSixteenBitPgmsLoad) {
  testing::TempDir dir;
  auto ascii = LoadRosMap(WriteMap(dir, "", "P2\n# comment\n3 1\n255\n0 254\n205\n", "a"));
  ASSERT_TRUE(ascii) << ascii.error().message;
  EXPECT_EQ(ascii->at(0, 0), CellState::kOccupied);
  EXPECT_EQ(ascii->at(1, 0), CellState::kFree);
  std::string wide = "P5\n2 1\n65535\n";
  wide += std::string("\x00\x00\xff\xff", 4);
  auto sixteen = LoadRosMap(WriteMap(dir, "", wide, "b"));
  ASSERT_TRUE(sixteen) << sixteen.error().message;
  EXPECT_EQ(sixteen->at(0, 0), CellState::kOccupied);
  EXPECT_EQ(sixteen->at(1, 0), CellState::kFree);
}

TEST(MapIoTest, WrongMagicNumberIsAClearError) {
  testing::TempDir dir;
  auto bad = LoadRosMap(WriteMap(dir, "", "P7\n3 1\n255\nabc"));
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kParse);
  EXPECT_THAT(bad.error().message, HasSubstr("magic"));
  auto text = LoadRosMap(WriteMap(dir, "", "hello world", "t"));
  ASSERT_FALSE(text);
  EXPECT_THAT(text.error().message, HasSubstr("magic"));
}

TEST(MapIoTest, SizeThatDisagreesWithTheDataIsAClearError) {
  testing::TempDir dir;
  auto short_data = LoadRosMap(WriteMap(dir, "", "P5\n4 4\n255\nabc"));
  ASSERT_FALSE(short_data);
  EXPECT_EQ(short_data.error().code, ErrorCode::kParse);
  EXPECT_THAT(short_data.error().message, HasSubstr("4x4"));
  auto long_data = LoadRosMap(WriteMap(dir, "", "P5\n1 1\n255\nabcdef", "l"));
  ASSERT_FALSE(long_data);
  auto ascii_short = LoadRosMap(WriteMap(dir, "", "P2\n3 1\n255\n0 1\n", "s"));
  ASSERT_FALSE(ascii_short);
  auto too_big = LoadRosMap(WriteMap(dir, "", "P5\n3 1\n100\n\x01\x02\xff", "v"));
  ASSERT_FALSE(too_big);
  EXPECT_THAT(too_big.error().message, HasSubstr("exceeds"));
  auto zero = LoadRosMap(WriteMap(dir, "", "P5\n0 0\n255\n", "z"));
  ASSERT_FALSE(zero);
}

TEST(MapIoTest, MissingKeysAndBadValuesAreNamed) {
  testing::TempDir dir;
  std::ofstream(dir.File("m.pgm"), std::ios::binary) << Pgm3x1(0, 0, 0);
  std::ofstream(dir.File("a.yaml")) << "image: m.pgm\norigin: [0, 0, 0]\n";
  EXPECT_THAT(LoadRosMap(dir.File("a.yaml")).error().message, HasSubstr("resolution"));
  std::ofstream(dir.File("b.yaml")) << "image: m.pgm\nresolution: 0\norigin: [0, 0, 0]\n";
  EXPECT_FALSE(LoadRosMap(dir.File("b.yaml")));
  std::ofstream(dir.File("c.yaml")) << "image: m.pgm\nresolution: 0.1\norigin: [0, .nan, 0]\n";
  EXPECT_THAT(LoadRosMap(dir.File("c.yaml")).error().message, HasSubstr("origin"));
  std::ofstream(dir.File("d.yaml")) << "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n"
                                    << "mode: fancy\n";
  EXPECT_THAT(LoadRosMap(dir.File("d.yaml")).error().message, HasSubstr("mode"));
  std::ofstream(dir.File("e.yaml")) << "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n"
                                    << "free_thresh: 0.9\noccupied_thresh: 0.2\n";
  EXPECT_THAT(LoadRosMap(dir.File("e.yaml")).error().message, HasSubstr("thresh"));
  auto missing = LoadRosMap(dir.File("none.yaml"));
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
}

TEST(MapIoTest, SavedFilesAreTheMapServerTrinaryFormat) {
  testing::TempDir dir;
  OccupancyGrid grid(GridGeometry{3, 2, 0.05, {-1.25, 0.5}});
  grid.set(0, 1, CellState::kOccupied);  // top-left
  grid.set(2, 0, CellState::kFree);      // bottom-right
  ASSERT_TRUE(SaveRosMap(grid, dir.File("out.yaml")));
  std::ifstream pgm(dir.File("out.pgm"), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(pgm)), std::istreambuf_iterator<char>());
  const std::string header = "P5\n3 2\n255\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  const std::string data = bytes.substr(header.size());
  ASSERT_EQ(data.size(), 6u);
  EXPECT_EQ(static_cast<std::uint8_t>(data[0]), 0);  // top row first
  EXPECT_EQ(static_cast<std::uint8_t>(data[1]), 205);
  EXPECT_EQ(static_cast<std::uint8_t>(data[5]), 254);
  std::ifstream yaml(dir.File("out.yaml"));
  const std::string text((std::istreambuf_iterator<char>(yaml)), std::istreambuf_iterator<char>());
  EXPECT_THAT(text, HasSubstr("image: out.pgm"));
  EXPECT_THAT(text, HasSubstr("origin: [-1.25, 0.5, 0.0]"));
  EXPECT_THAT(text, HasSubstr("mode: trinary"));
  EXPECT_THAT(text, ::testing::Not(HasSubstr("nan")));
  // OpenCV reads our PGM as the same image.
  const cv::Mat cv_image = cv::imread(dir.File("out.pgm"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(cv_image.rows, 2);
  EXPECT_EQ(cv_image.at<std::uint8_t>(0, 0), 0);
}

TEST(MapIoTest, FailedSavesLeaveNoFiles) {
  testing::TempDir dir;
  OccupancyGrid empty(GridGeometry{0, 0, 0.05, {0, 0}});
  EXPECT_FALSE(SaveRosMap(empty, dir.File("e.yaml")));
  OccupancyGrid grid(GridGeometry{2, 2, 0.05, {0, 0}});
  EXPECT_FALSE(SaveRosMap(grid, dir.File("missing/dir/m.yaml")));
  EXPECT_FALSE(SaveRosMap(grid, dir.File("m.png")));
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(MapIoTest, ColourPngMapsLoadLikeMapServer) {
  testing::TempDir dir;
  cv::Mat img(1, 2, CV_8UC3);
  img.at<cv::Vec3b>(0, 0) = {0, 0, 0};
  img.at<cv::Vec3b>(0, 1) = {254, 254, 254};
  cv::imwrite(dir.File("c.png"), img);
  std::ofstream(dir.File("c.yaml")) << "image: c.png\nresolution: 0.1\norigin: [0, 0, 0]\n";
  auto grid = LoadRosMap(dir.File("c.yaml"));
  ASSERT_TRUE(grid) << grid.error().message;
  EXPECT_EQ(grid->at(0, 0), CellState::kOccupied);
  EXPECT_EQ(grid->at(1, 0), CellState::kFree);
}

TEST(MapIoTest, AYamlWhoseImageIsNotItsPairIsRefused) {
  testing::TempDir dir;
  OccupancyGrid a(GridGeometry{7, 5, 0.1, {0, 0}});
  OccupancyGrid b(GridGeometry{7, 5, 0.1, {0, 0}}, CellState::kFree);
  ASSERT_TRUE(SaveRosMap(a, dir.File("a.yaml")));
  ASSERT_TRUE(SaveRosMap(b, dir.File("b.yaml")));
  // As a crash between the two renames would leave it: b's image under a's YAML.
  std::filesystem::copy_file(dir.File("b.pgm"), dir.File("a.pgm"),
                             std::filesystem::copy_options::overwrite_existing);
  auto mixed = LoadRosMap(dir.File("a.yaml"));
  ASSERT_FALSE(mixed);
  EXPECT_THAT(mixed.error().message, HasSubstr("image_checksum"));
  OccupancyGrid c(GridGeometry{3, 5, 0.1, {0, 0}});
  ASSERT_TRUE(SaveRosMap(c, dir.File("c.yaml")));
  std::filesystem::copy_file(dir.File("c.pgm"), dir.File("b.pgm"),
                             std::filesystem::copy_options::overwrite_existing);
  auto sized = LoadRosMap(dir.File("b.yaml"));
  ASSERT_FALSE(sized);
  EXPECT_THAT(sized.error().message, HasSubstr("image_width x image_height = 7 x 5"));
  // No temporaries are left beside the pair.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += !e.path().empty();
  EXPECT_EQ(files, 6);
}

TEST(MapIoTest, SizesAndResolutionOutsideTheLimitsAreRefusedBeforeAllocating) {
  auto ascii = DecodePgm("P2 100000 100000 255\n0 0 0\n", "big.pgm");
  ASSERT_FALSE(ascii);
  EXPECT_THAT(ascii.error().message, HasSubstr("outside the limit of 1..65536 per side"));
  auto area = DecodePgm("P5 60000 60000 255\n", "area.pgm");
  ASSERT_FALSE(area);
  EXPECT_THAT(area.error().message, HasSubstr("exceeds the limit of 134217728"));
  auto claims = DecodePgm("P2 10000 10000 255\n0 0 0\n", "short.pgm");
  ASSERT_FALSE(claims);
  EXPECT_THAT(claims.error().message, HasSubstr("but the file holds"));
  auto tiny = ParseRosMapYaml("image: m.pgm\nresolution: 1e-12\norigin: [0, 0, 0]\n", "m.yaml");
  ASSERT_FALSE(tiny);
  EXPECT_THAT(tiny.error().message, HasSubstr("resolution 1e-12 m is outside the limit"));
  auto far = ParseRosMapYaml("image: m.pgm\nresolution: 0.05\norigin: [1e12, 0, 0]\n", "m.yaml");
  ASSERT_FALSE(far);
  EXPECT_THAT(far.error().message,
              HasSubstr("origin x = 1000000000000 is outside the limit of +-100000 m"));
  // A PNG whose IHDR claims 2^31 x 2^31 pixels: refused from the header, nothing decoded.
  std::string png("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\x80\0\0\0\x80\0\0\0\x08\0\0\0\0", 29);
  RosMapMetadata meta;
  auto huge = DecodeRosMapImage(meta, png, "huge.png", "huge.yaml");
  ASSERT_FALSE(huge);
  EXPECT_THAT(huge.error().message, HasSubstr("huge.png: image size 2147483648 x 2147483648"));
}

}  // namespace
}  // namespace floornav::mapping
