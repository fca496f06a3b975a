#include "floornav/camera/floor_lookup.h"

#include <gtest/gtest.h>

#include "floornav/camera/testing/synthetic_floor.h"

namespace floornav::camera {
namespace {

FloorCamera Camera(const testing::SyntheticMount& mount) {
  auto cam = MakeFloorCamera(mount.width_px, mount.height_px, testing::TrueHImageBase(mount), {});
  EXPECT_TRUE(cam.has_value());
  return *cam;
}

TEST(FloorLookupTest, AgreesWithPixelToBaseEverywhere) {
  // Pitch 15 deg: the top of the image sees above the horizon.
  FloorCamera cam = Camera(testing::SyntheticMount{.pitch_deg = 15});
  cam.T_base_floor = Pose2{0.2, -0.1, 0.3};
  const FloorLookup lut = BuildFloorLookup(cam, 1e6);
  int valid = 0, invalid = 0;
  for (int v = 0; v < cam.height_px; v += 7) {
    for (int u = 0; u < cam.width_px; u += 5) {
      const auto expected = PixelToBase(cam, {double(u), double(v)});
      const auto got = lut.At(u, v);
      ASSERT_EQ(expected.has_value(), got.has_value()) << u << "," << v;
      if (expected) {
        EXPECT_NEAR(got->x, expected->x, 1e-5 * std::max(1.0, std::abs(expected->x)));
        EXPECT_NEAR(got->y, expected->y, 1e-5 * std::max(1.0, std::abs(expected->y)));
        ++valid;
      } else {
        ++invalid;
      }
    }
  }
  EXPECT_GT(valid, 0);
  EXPECT_GT(invalid, 0);  // the horizon is in view
  EXPECT_FALSE(lut.At(-1, 0).has_value());
  EXPECT_FALSE(lut.At(cam.width_px, 0).has_value());
}

TEST(FloorLookupTest, RangeLimitMarksFarPixelsInvalid) {
  const FloorCamera cam = Camera(testing::SyntheticMount{.pitch_deg = 15});
  const FloorLookup lut = BuildFloorLookup(cam, 5.0);
  for (int v = 0; v < cam.height_px; v += 11) {
    for (int u = 0; u < cam.width_px; u += 13) {
      if (auto p = lut.At(u, v)) {
        EXPECT_LE(Norm(*p), 5.0 + 1e-6);
      }
    }
  }
  EXPECT_TRUE(lut.At(cam.width_px / 2, cam.height_px - 1).has_value());
}

TEST(FloorLookupTest, LensModelIsApplied) {
  FloorCamera cam = Camera(testing::SyntheticMount{});
  cam.lens = LensModel{};
  cam.lens->K << 520, 0, 383.5, 0, 520, 255.5, 0, 0, 1;
  cam.lens->distortion = {-0.2, 0.05, 0, 0, 0};
  const FloorLookup lut = BuildFloorLookup(cam);
  for (const auto& [u, v] : {std::pair{10, 500}, {700, 300}, {384, 256}}) {
    const auto expected = PixelToBase(cam, {double(u), double(v)});
    ASSERT_TRUE(expected.has_value());
    EXPECT_NEAR(lut.At(u, v)->x, expected->x, 1e-5);
    EXPECT_NEAR(lut.At(u, v)->y, expected->y, 1e-5);
  }
}

TEST(ProjectionTest, BaseToPixelInvertsPixelToBaseWithAndWithoutLens) {
  FloorCamera cam = Camera(testing::SyntheticMount{});
  cam.T_base_floor = Pose2{0.4, 0.1, -0.7};
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      cam.lens = LensModel{};
      cam.lens->K << 520, 0, 383.5, 0, 520, 255.5, 0, 0, 1;
      cam.lens->distortion = {-0.25, 0.07, 0.001, -0.001, 0};
    }
    for (const Point2 px : {Point2{5, 505}, Point2{760, 300}, Point2{384, 100}}) {
      auto b = PixelToBase(cam, px);
      ASSERT_TRUE(b.has_value());
      auto back = BaseToPixel(cam, *b);
      ASSERT_TRUE(back.has_value());
      EXPECT_NEAR(back->x, px.x, 1e-6);
      EXPECT_NEAR(back->y, px.y, 1e-6);
    }
  }
}

TEST(ProjectionTest, PixelsAboveTheHorizonHaveNoFloorPoint) {
  const FloorCamera cam = Camera(testing::SyntheticMount{.pitch_deg = 10});
  EXPECT_FALSE(PixelToBase(cam, {384, 0}).has_value());
  EXPECT_TRUE(PixelToBase(cam, {384, 511}).has_value());
  // A point behind the camera never projects.
  EXPECT_FALSE(BaseToPixel(cam, {-3, 0}).has_value());
}

}  // namespace
}  // namespace floornav::camera
