#include "floornav/core/file_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/core.hpp>

#include "floornav/core/image_io.h"
#include "floornav/core/testing/test_support.h"

namespace floornav {
namespace {

TEST(FileUtilTest, AtomicWriteReplacesContentAndLeavesNoTemporaries) {
  testing::TempDir dir;
  const auto path = dir.File("out.txt");
  ASSERT_TRUE(WriteFileAtomic(path, "first"));
  ASSERT_TRUE(WriteFileAtomic(path, "second"));
  EXPECT_EQ(*ReadFile(path), "second");
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST(FileUtilTest, WriteIntoMissingDirectoryFailsClearly) {
  testing::TempDir dir;
  auto result = WriteFileAtomic(dir.File("missing/out.txt"), "x");
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, ErrorCode::kNotFound);
}

TEST(FileUtilTest, FailedWriteKeepsTheOldFile) {
  testing::TempDir dir;
  const auto path = dir.File("keep.txt");
  ASSERT_TRUE(WriteFileAtomic(path, "old"));
  auto result = WriteViaTempFile(path, [](const std::string&) { return false; });
  EXPECT_FALSE(result);
  EXPECT_EQ(*ReadFile(path), "old");
}

TEST(ImageIoTest, CorruptAndMissingImagesGiveSpecificErrors) {
  testing::TempDir dir;
  EXPECT_EQ(ReadColorImage(dir.File("none.png")).error().code, ErrorCode::kNotFound);
  ASSERT_TRUE(WriteFileAtomic(dir.File("bad.png"), "\x89PNG garbage"));
  EXPECT_EQ(ReadColorImage(dir.File("bad.png")).error().code, ErrorCode::kParse);
  // A PNM magic number glued to a comment, with a DICOM signature at byte 128: refused before
  // OpenCV would hand it to its DICOM decoder (which aborts on it).
  std::string dicom_like = "P1#" + std::string(125, 'E') + "DICM" + std::string(16, '\0');
  auto refused = DecodeImage(dicom_like, "map.pgm", -1);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::kParse);
  EXPECT_NE(refused.error().message.find("map.pgm: PNM header"), std::string::npos);
  EXPECT_TRUE(DecodeImage("P1\n2 1\n0 1\n", "ok.pbm", -1));
  EXPECT_TRUE(DecodeImage("P1\n# a comment\n2 # another\n1\n0 1\n", "ok.pbm", -1));
  // Headers OpenCV reads as another size than a lenient reader would: a '#' glued to a number
  // (OpenCV takes the digits after it as the next number), a comment ended by '\r'.
  for (const char* header : {"P1\n888#888880\n102\n", "P5 8 8#\n255\n"}) {
    auto glued = DecodeImage(header, "map.pgm", -1);
    ASSERT_FALSE(glued) << header;
    EXPECT_NE(glued.error().message.find("must be followed by whitespace"), std::string::npos)
        << glued.error().message;
  }
  // 1,000,000 x 1,000 after the '\r' (OpenCV's reading): over the limit, refused before decoding.
  auto cr = DecodeImage("P6\n#c\r1000000 1000\n#\n255\n", "map.ppm", -1);
  ASSERT_FALSE(cr);
  EXPECT_NE(cr.error().message.find("1000000 x 1000"), std::string::npos) << cr.error().message;
}

TEST(ImageIoTest, GraySixteenBitAndAlphaImagesBecomeBgr8) {
  testing::TempDir dir;
  cv::Mat gray16(4, 5, CV_16UC1, cv::Scalar(65535));
  ASSERT_TRUE(WriteImageAtomic(dir.File("g16.png"), gray16));
  auto bgr = ReadColorImage(dir.File("g16.png"));
  ASSERT_TRUE(bgr);
  EXPECT_EQ(bgr->type(), CV_8UC3);
  EXPECT_EQ(bgr->at<cv::Vec3b>(0, 0)[0], 255);
  cv::Mat rgba(3, 3, CV_8UC4, cv::Scalar(10, 20, 30, 40));
  ASSERT_TRUE(WriteImageAtomic(dir.File("a.png"), rgba));
  auto from_alpha = ReadColorImage(dir.File("a.png"));
  ASSERT_TRUE(from_alpha);
  EXPECT_EQ(from_alpha->at<cv::Vec3b>(1, 1), cv::Vec3b(10, 20, 30));
}

}  // namespace
}  // namespace floornav
