#include "floornav/camera/procedure.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace floornav::camera {
namespace {

using ::testing::HasSubstr;

TEST(ViewsCsvTest, ParsesRowsWithHeaderCommentsAndBlankLines) {
  auto rows = ParseViewsCsv("image,x,y,yaw\n# a comment\n\na.png, 0.1, -0.2, 0.3\nb.png,1,2,3\n",
                            "views.csv");
  ASSERT_TRUE(rows.has_value()) << rows.error().message;
  ASSERT_EQ(rows->size(), 2u);
  EXPECT_EQ((*rows)[0].image, "a.png");
  EXPECT_EQ((*rows)[0].T_odom_base, (Pose2{0.1, -0.2, 0.3}));
  EXPECT_EQ((*rows)[0].line, 4);
}

TEST(ViewsCsvTest, MissingColumnIsNamedWithItsLine) {
  auto rows = ParseViewsCsv("a.png,0,0,0\nb.png,1,2\n", "views.csv");
  ASSERT_FALSE(rows.has_value());
  EXPECT_EQ(rows.error().code, ErrorCode::kParse);
  EXPECT_THAT(rows.error().message, HasSubstr("views.csv:2"));
  EXPECT_THAT(rows.error().message, HasSubstr("4 columns"));
}

TEST(ViewsCsvTest, NaNAndTextValuesAreRejected) {
  auto nan = ParseViewsCsv("a.png,0,nan,0\n", "v.csv");
  ASSERT_FALSE(nan.has_value());
  EXPECT_THAT(nan.error().message, HasSubstr("y_m must be finite"));
  auto text = ParseViewsCsv("a.png,0,0,0\nb.png,0,zero,0\n", "v.csv");
  ASSERT_FALSE(text.has_value());
  EXPECT_THAT(text.error().message, HasSubstr("v.csv:2: y_m is not a number"));
  EXPECT_FALSE(ParseViewsCsv("", "v.csv").has_value());
}

TEST(BoardSizeTest, ParsesColsByRowsAndRejectsTheRest) {
  auto ok = ParseBoardSize("9x6");
  ASSERT_TRUE(ok.has_value());
  EXPECT_EQ(ok->first, 9);
  EXPECT_EQ(ok->second, 6);
  for (const char* bad : {"9", "9x", "x6", "9x6x2", "1x6", "9by6"}) {
    EXPECT_FALSE(ParseBoardSize(bad).has_value()) << bad;
  }
}

}  // namespace
}  // namespace floornav::camera
