#include "floornav/vision/photo_eval.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <regex>

namespace floornav::vision {

namespace fs = std::filesystem;

Expected<std::vector<int>> HospitalFloorSplit(const fs::path& splits_yaml,
                                              const std::string& half) {
  if (!fs::exists(splits_yaml)) {
    return MakeError(ErrorCode::kNotFound, "{}: no such file", splits_yaml.string());
  }
  std::vector<int> numbers;
  try {
    const YAML::Node items = YAML::LoadFile(splits_yaml.string())["hospital_floor"][half];
    if (!items || !items.IsSequence()) {
      return MakeError(ErrorCode::kParse, "{}: no hospital_floor.{} list", splits_yaml.string(),
                       half);
    }
    const std::regex range(R"(\s*(\d+)\s*-\s*(\d+)\s*)");
    for (const auto& item : items) {
      const std::string text = item.as<std::string>();
      std::smatch m;
      if (std::regex_match(text, m, range)) {
        for (int n = std::stoi(m[1]); n <= std::stoi(m[2]); ++n) numbers.push_back(n);
      } else {
        numbers.push_back(std::stoi(text));
      }
    }
  } catch (const std::exception& e) {
    return MakeError(ErrorCode::kParse, "{}: {}", splits_yaml.string(), e.what());
  }
  return numbers;
}

namespace {

Expected<LabelledImage> LoadPair(const fs::path& image, const fs::path& mask, std::string name) {
  LabelledImage out{std::move(name), cv::imread(image.string(), cv::IMREAD_COLOR),
                    cv::imread(mask.string(), cv::IMREAD_GRAYSCALE)};
  if (out.bgr.empty()) return MakeError(ErrorCode::kNotFound, "{}: cannot read", image.string());
  if (out.truth.empty() || out.truth.size() != out.bgr.size()) {
    return MakeError(ErrorCode::kNotFound, "{}: cannot read, or not the image's size",
                     mask.string());
  }
  out.truth = out.truth > 127;
  return out;
}

cv::Mat BottomThird(const cv::Mat& m) { return m.rowRange(m.rows - m.rows / 3, m.rows); }

void Add(MaskScore& sum, const MaskScore& s) {
  sum.iou += s.iou;
  sum.precision += s.precision;
  sum.recall += s.recall;
}

void Divide(MaskScore& sum, int n) {
  sum.iou /= n;
  sum.precision /= n;
  sum.recall /= n;
}

}  // namespace

Expected<std::vector<LabelledImage>> LoadHospitalPhotos(const fs::path& folder,
                                                        const std::vector<int>& numbers) {
  std::vector<LabelledImage> out;
  for (int n : numbers) {
    const std::string file = "floor" + std::to_string(n) + ".png";
    auto pair =
        LoadPair(folder / "images" / file, folder / "masks" / file, "floor" + std::to_string(n));
    if (!pair) return tl::unexpected(pair.error());
    out.push_back(std::move(*pair));
  }
  return out;
}

Expected<std::vector<LabelledImage>> LoadSimFrames(const fs::path& folder) {
  std::vector<fs::path> images;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() == ".png" && name.find("_mask") == std::string::npos) {
      images.push_back(entry.path());
    }
  }
  if (ec) return MakeError(ErrorCode::kNotFound, "{}: {}", folder.string(), ec.message());
  std::sort(images.begin(), images.end());
  std::vector<LabelledImage> out;
  for (const auto& image : images) {
    const fs::path mask = image.parent_path() / (image.stem().string() + "_mask.png");
    auto pair = LoadPair(image, mask, image.stem().string());
    if (!pair) return tl::unexpected(pair.error());
    out.push_back(std::move(*pair));
  }
  return out;
}

Expected<ProfileFigures> ScoreProfile(const SegmentationOptions& options,
                                      const std::vector<LabelledImage>& images) {
  ProfileFigures f;
  for (const LabelledImage& image : images) {
    FloorSegmenter segmenter(options);
    auto mask = segmenter.Segment(image.bgr);
    if (!mask) return MakeError(mask.error().code, "{}: {}", image.name, mask.error().message);
    Add(f.all, ScoreMask(*mask, image.truth));
    Add(f.bottom_third, ScoreMask(BottomThird(*mask), BottomThird(image.truth)));
    ++f.images;
  }
  if (f.images > 0) {
    Divide(f.all, f.images);
    Divide(f.bottom_third, f.images);
  }
  return f;
}

}  // namespace floornav::vision
