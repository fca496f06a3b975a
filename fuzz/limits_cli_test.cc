// The damaged inputs of docs/limits.md through the CLI: each is refused with exit 1, a one-line
// message naming the file, the field and the limit, and no output file, quickly, under a 3 GB
// address-space limit (ulimit -v; not under the sanitizers, whose shadow memory needs more).
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "floornav/app/testing_cli.h"
#include "floornav/core/testing/test_support.h"

namespace floornav {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class LimitsCliTest : public ::testing::Test {
 protected:
  std::string F(const std::string& name) const { return dir_.File(name); }
  void Write(const std::string& name, const std::string& text) const {
    std::ofstream(F(name), std::ios::binary) << text;
  }

  // Runs floornav with `args`; expects exit 1, one stderr line holding every `needles`, no
  // file at `output` (or an empty folder), within a few seconds.
  void ExpectRefused(const std::string& args, const std::string& output,
                     const std::vector<std::string>& needles) const {
    const bool sanitized = std::getenv("FLOORNAV_SANITIZED") != nullptr;
    const std::string exe =
        sanitized ? std::string(FLOORNAV_EXE) : "ulimit -v 3000000; " + std::string(FLOORNAV_EXE);
    const auto start = std::chrono::steady_clock::now();
    const auto r = app::testing::RunFloornav(exe, args);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    SCOPED_TRACE(args + "\nstderr: " + r.err);
    EXPECT_EQ(r.exit_code, 1);
    std::string line = r.err;
    while (!line.empty() && line.back() == '\n') line.pop_back();
    EXPECT_FALSE(line.empty());
    EXPECT_EQ(line.find('\n'), std::string::npos) << "more than one line";
    for (const auto& needle : needles) EXPECT_THAT(line, HasSubstr(needle));
    if (fs::is_directory(output)) {
      EXPECT_TRUE(fs::is_empty(output)) << output << " holds files";
    } else {
      EXPECT_FALSE(fs::exists(output)) << output << " was written";
    }
    if (!sanitized) {
      EXPECT_LT(seconds, 10.0);  // an allocation or a hang would take far longer
    }
  }

  void WriteMapYaml(const std::string& name, const std::string& image, double resolution) const {
    Write(name, fmt::format("image: {}\nresolution: {}\norigin: [0, 0, 0]\n", image, resolution));
  }

  testing::TempDir dir_;
};

TEST_F(LimitsCliTest, ACameraFileClaimingAHugeImageIsRefused) {
  Write("camera.yaml",
        "floornav_camera_version: 1\nimage_width: 2000000000\nimage_height: 2000000000\n"
        "target: {type: square, size_m: 0.21}\n"
        "H_image_floor: [0, -1000, 384, -1000, 0, 900, 0, 0, 1]\n"
        "H_floor_image: [0, -0.001, 0.9, -0.001, 0, 0.384, 0, 0, 1]\n");
  ExpectRefused("mission --world office --goal room_se --no-progress --camera " + F("camera.yaml") +
                    " --out " + F("out"),
                F("out"), {"camera.yaml", "image_width", "outside the limit of 1..16384"});
}

TEST_F(LimitsCliTest, AWorldVertexFarAwayIsRefused) {
  Write("far.yaml", "walls:\n  - points: [[0, 0], [10, 0], [1e12, 5]]\n");
  ExpectRefused("world-image --world " + F("far.yaml") + " --out " + F("w.png"), F("w.png"),
                {"far.yaml", "walls[0].points[2].x", "outside the limit of +-100000 m"});
}

TEST_F(LimitsCliTest, AWorldLargerThanTheExtentLimitIsRefused) {
  Write("wide.yaml", "walls:\n  - points: [[0, 0], [9000, 0]]\n");
  ExpectRefused("world-image --world " + F("wide.yaml") + " --out " + F("w.png"), F("w.png"),
                {"wide.yaml", "bounds", "limit of 500 m"});
}

TEST_F(LimitsCliTest, AnAsciiPgmHeaderClaimingTenGigabytesIsRefused) {
  Write("big.pgm", "P2 100000 100000 255\n0 0 0\n");
  WriteMapYaml("big.yaml", "big.pgm", 0.05);
  ExpectRefused("plan --map " + F("big.yaml") + " --from 1,1 --to 2,2 --png " + F("p.png"),
                F("p.png"), {"big.pgm", "PGM size 100000 x 100000", "limit of 1..65536"});
}

TEST_F(LimitsCliTest, ATinyResolutionIsRefused) {
  Write("m.pgm", std::string("P5 2 2 255\n") + std::string(4, '\xfe'));
  WriteMapYaml("m.yaml", "m.pgm", 1e-12);
  ExpectRefused("plan --map " + F("m.yaml") + " --from 0,0 --to 0.1,0.1 --png " + F("p.png"),
                F("p.png"), {"m.yaml", "resolution 1e-12 m", "limit of 0.001..100 m"});
}

TEST_F(LimitsCliTest, APngHeaderClaimingHugeDimensionsIsRefusedBeforeDecoding) {
  Write("huge.png", std::string("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\x80\0\0\0\x80\0\0\0\x08\0\0\0\0"
                                "\0\0\0\0",
                                33));
  WriteMapYaml("huge.yaml", "huge.png", 0.05);
  ExpectRefused("plan --map " + F("huge.yaml") + " --from 1,1 --to 2,2 --png " + F("p.png"),
                F("p.png"),
                {"huge.png", "image size 2147483648 x 2147483648", "limit of 1..65536"});
}

TEST_F(LimitsCliTest, AMovingAiMapClaimingTenGigacellsIsRefused) {
  Write("huge.map", "type octile\nheight 100000\nwidth 100000\nmap\n....\n");
  ExpectRefused("plan --map " + F("huge.map") + " --from 1,1 --to 2,2 --png " + F("p.png"),
                F("p.png"), {"huge.map", "map size 100000 x 100000", "limit of 1..65536"});
}

TEST_F(LimitsCliTest, AMapWorldWithAHugePgmHeaderIsRefused) {
  Write("big.pgm", "P5 60000 60000 255\n");
  WriteMapYaml("big.yaml", "big.pgm", 0.05);
  ExpectRefused("mission --world " + F("big.yaml") + " --explore --no-progress --out " + F("out"),
                F("out"), {"big.pgm", "PGM area", "limit of 134217728"});
}

}  // namespace
}  // namespace floornav
