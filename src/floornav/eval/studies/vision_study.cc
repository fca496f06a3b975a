#include "floornav/eval/studies/vision_study.h"

#include <fmt/format.h>

#include <filesystem>

#include "floornav/core/image_io.h"

namespace floornav::eval::studies {
namespace {

struct Photo {
  std::string name;
  cv::Mat image;
  cv::Mat truth;
};

Expected<std::vector<Photo>> LoadPhotos(const VisionStudyInputs& in) {
  const std::filesystem::path root = std::filesystem::path(in.data_dir) / "vision/hospital-floor";
  std::vector<Photo> photos;
  for (int n : in.photos) {
    Photo p;
    p.name = fmt::format("floor{}", n);
    auto image = ReadColorImage((root / "images" / (p.name + ".png")).string());
    if (!image) return tl::unexpected(image.error());
    auto truth = ReadGrayImage((root / "masks" / (p.name + ".png")).string());
    if (!truth) return tl::unexpected(truth.error());
    if (truth->size() != image->size()) {
      return MakeError(ErrorCode::kInvalidArgument, "{}: mask is {}x{} but the photo is {}x{}",
                       p.name, truth->cols, truth->rows, image->cols, image->rows);
    }
    p.image = std::move(*image);
    p.truth = std::move(*truth);
    photos.push_back(std::move(p));
  }
  return photos;
}

// The image's bottom third (rows from 2h/3 down), shared with the original.
cv::Mat BottomThird(const cv::Mat& m) { return m.rowRange(2 * m.rows / 3, m.rows); }

struct Sums {
  double iou = 0.0, precision = 0.0, recall = 0.0;
  void Add(const vision::MaskScore& s) {
    iou += s.iou;
    precision += s.precision;
    recall += s.recall;
  }
};

void Emit(const std::string& profile, const std::string& region, const Sums& sums, int n,
          std::vector<Measurement>& out) {
  const std::string conditions = fmt::format("profile {}, {}", profile, region);
  const double d = n > 0 ? n : 1;
  out.push_back({"vision", "floor IoU", conditions, sums.iou / d, n});
  out.push_back({"vision", "precision", conditions, sums.precision / d, n});
  out.push_back({"vision", "recall", conditions, sums.recall / d, n});
}

}  // namespace

Expected<std::vector<Measurement>> RunVisionStudy(const VisionStudyInputs& in,
                                                  const ProgressFn& progress) {
  auto photos = LoadPhotos(in);
  if (!photos) return tl::unexpected(photos.error());
  std::vector<std::string> profiles = in.profiles;
  if (profiles.empty()) {
    for (const auto& name : vision::ProfileNames()) {
      if (name != "custom") profiles.push_back(name);  // custom = the caller's own switches
    }
  }
  std::vector<Measurement> out;
  for (const auto& profile : profiles) {
    vision::SegmentationOptions options = in.base;
    options.profile = profile;
    options.keep_debug = false;
    if (auto ok = vision::Validate(options); !ok) return tl::unexpected(ok.error());
    if (progress) progress(fmt::format("vision: profile {} on {} photos", profile, photos->size()));
    Sums all, bottom;
    for (const auto& p : *photos) {
      vision::FloorSegmenter segmenter(options);
      auto mask = segmenter.Segment(p.image);
      if (!mask) return MakeError(mask.error().code, "{}: {}", p.name, mask.error().message);
      all.Add(vision::ScoreMask(*mask, p.truth));
      bottom.Add(vision::ScoreMask(BottomThird(*mask), BottomThird(p.truth)));
    }
    const int n = static_cast<int>(photos->size());
    Emit(profile, "all pixels", all, n, out);
    Emit(profile, "bottom third", bottom, n, out);
  }
  return out;
}

}  // namespace floornav::eval::studies
