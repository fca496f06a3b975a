// floornav_vision_figures: the floor-segmentation figures of docs/vision.md.
//
//   floornav_vision_figures --photos DATA/vision/hospital-floor --splits eval/splits.yaml
//       [--sim NAME=DIR]... [--picture OUT.png --picture-photos 12,33,57]
//
// Prints, per profile (paper, default, learned), floor IoU, precision and recall (per-image
// means) on the validation and tune halves of the hospital-floor photos, over all pixels and
// over the bottom third; then the same for each --sim folder of floornav_sim_frames output.
// --picture writes a sheet: per photo, the photo and the overlays of each profile.
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "floornav/vision/floor_segmenter.h"
#include "floornav/vision/photo_eval.h"

namespace floornav::vision {
namespace {

const char* const kProfiles[] = {"paper", "default", "learned"};

struct Args {
  std::string photos;
  std::string splits;
  std::vector<std::pair<std::string, std::string>> sims;  // name, folder
  std::string picture;
  std::vector<int> picture_photos;
};

void PrintRow(const std::string& data, const char* profile, const ProfileFigures& f) {
  std::printf("| %-22s | %-8s | %5.3f | %5.3f | %5.3f | %5.3f | %5.3f | %5.3f |\n", data.c_str(),
              profile, f.all.iou, f.all.precision, f.all.recall, f.bottom_third.iou,
              f.bottom_third.precision, f.bottom_third.recall);
}

Expected<void> PrintTable(
    const std::vector<std::pair<std::string, std::vector<LabelledImage>>>& sets) {
  std::printf("| %-22s | %-8s | IoU   | prec. | rec.  | IoU b | prec. b | rec. b |\n", "data",
              "profile");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (const auto& [name, images] : sets) {
    for (const char* profile : kProfiles) {
      SegmentationOptions o;
      o.profile = profile;
      auto f = ScoreProfile(o, images);
      if (!f) return tl::unexpected(f.error());
      PrintRow(name + " (" + std::to_string(f->images) + ")", profile, *f);
    }
  }
  return {};
}

Expected<void> WritePicture(const std::vector<LabelledImage>& photos, const std::string& path) {
  const cv::Size cell(320, 213);
  std::vector<cv::Mat> rows;
  for (const LabelledImage& photo : photos) {
    std::vector<cv::Mat> cells;
    cv::Mat truth = MakeOverlay(photo.bgr, photo.truth);
    for (const char* profile : kProfiles) {
      SegmentationOptions o;
      o.profile = profile;
      FloorSegmenter segmenter(o);
      auto mask = segmenter.Segment(photo.bgr);
      if (!mask) return tl::unexpected(mask.error());
      cells.push_back(MakeOverlay(photo.bgr, *mask));
    }
    cells.insert(cells.begin(), truth);
    const char* const labels[] = {"truth", "paper", "default", "learned"};
    for (std::size_t i = 0; i < cells.size(); ++i) {
      cv::resize(cells[i], cells[i], cell, 0, 0, cv::INTER_AREA);
      const std::string text = photo.name + " " + labels[i];
      cv::putText(cells[i], text, {6, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 3);
      cv::putText(cells[i], text, {6, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55,
                  cv::Scalar(255, 255, 255), 1);
    }
    cv::Mat row;
    cv::hconcat(cells, row);
    rows.push_back(row);
  }
  cv::Mat sheet;
  cv::vconcat(rows, sheet);
  if (!cv::imwrite(path, sheet)) return MakeError(ErrorCode::kIo, "{}: cannot write", path);
  return {};
}

Expected<void> Run(const Args& args) {
  std::vector<std::pair<std::string, std::vector<LabelledImage>>> sets;
  for (const char* half : {"validation", "tune"}) {
    auto numbers = HospitalFloorSplit(args.splits, half);
    if (!numbers) return tl::unexpected(numbers.error());
    auto photos = LoadHospitalPhotos(args.photos, *numbers);
    if (!photos) return tl::unexpected(photos.error());
    sets.emplace_back(std::string("hospital ") + half, std::move(*photos));
  }
  for (const auto& [name, folder] : args.sims) {
    auto frames = LoadSimFrames(folder);
    if (!frames) return tl::unexpected(frames.error());
    sets.emplace_back(name, std::move(*frames));
  }
  if (auto ok = PrintTable(sets); !ok) return ok;
  if (args.picture.empty()) return {};
  auto photos = LoadHospitalPhotos(args.photos, args.picture_photos);
  if (!photos) return tl::unexpected(photos.error());
  return WritePicture(*photos, args.picture);
}

std::vector<int> ParseList(const std::string& text) {
  std::vector<int> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) out.push_back(std::stoi(item));
  return out;
}

}  // namespace
}  // namespace floornav::vision

int main(int argc, char** argv) {
  floornav::vision::Args args;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    const std::string value = argv[i + 1];
    if (key == "--photos") {
      args.photos = value;
    } else if (key == "--splits") {
      args.splits = value;
    } else if (key == "--sim") {
      const auto eq = value.find('=');
      args.sims.emplace_back(value.substr(0, eq),
                             eq == std::string::npos ? value : value.substr(eq + 1));
    } else if (key == "--picture") {
      args.picture = value;
    } else if (key == "--picture-photos") {
      args.picture_photos = floornav::vision::ParseList(value);
    } else {
      std::fprintf(stderr, "floornav_vision_figures: unknown option %s\n", key.c_str());
      return 2;
    }
  }
  if (args.photos.empty() || args.splits.empty() || argc % 2 == 0) {
    std::fprintf(stderr,
                 "usage: floornav_vision_figures --photos DIR --splits FILE [--sim NAME=DIR]... "
                 "[--picture OUT.png --picture-photos N,N,...]\n");
    return 2;
  }
  if (auto ok = floornav::vision::Run(args); !ok) {
    std::fprintf(stderr, "floornav_vision_figures: %s\n", ok.error().message.c_str());
    return 1;
  }
  return 0;
}
