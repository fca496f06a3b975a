// floornav segment IMAGE... --out-dir DIR [--profile NAME] [--overlay] [--debug]
//                           [--score-masks MASKDIR] [--reference] [--model FILE.onnx]
// Writes DIR/<stem>.png floor masks (255 floor, 0 not floor, the input's size) and, with
// --score-masks, prints per-image and mean floor IoU, precision and recall.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/core/file_util.h"
#include "floornav/core/image_io.h"
#include "floornav/core/json_text.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::app {
namespace {

struct SegmentArgs {
  std::vector<std::string> images;
  std::string out_dir;
  std::string profile;
  std::string score_masks;
  std::string model;
  bool overlay = false;
  bool debug = false;
  bool reference = false;
};

struct ImageResult {
  std::string stem;
  double ms = 0.0;
  std::optional<vision::MaskScore> score;
};

Expected<void> WriteOut(const std::string& dir, const std::string& name, const cv::Mat& image) {
  return WriteImageAtomic((std::filesystem::path(dir) / name).string(), image);
}

Expected<void> Run(const SegmentArgs& args, const GlobalOptions& globals) {
  if (args.out_dir.empty() && args.score_masks.empty()) {
    return MakeError(ErrorCode::kUsage, "give --out-dir DIR (and/or --score-masks MASKDIR)");
  }
  auto config = LoadFloornavConfig(globals);
  if (!config) return tl::unexpected(config.error());
  vision::SegmentationOptions options = config->vision;
  if (!args.profile.empty()) options.profile = args.profile;
  if (!args.model.empty()) options.model_path = args.model;
  options.keep_debug = options.keep_debug || args.debug || args.overlay;
  if (auto ok = vision::Validate(options); !ok) {
    return MakeError(ErrorCode::kUsage, "{}", ok.error().message);
  }
  if (!args.out_dir.empty()) {
    if (auto ok = EnsureDirectory(args.out_dir); !ok) return ok;
  }

  std::vector<ImageResult> results;
  for (const auto& path : args.images) {
    auto image = ReadColorImage(path);
    if (!image) return tl::unexpected(image.error());
    ImageResult result;
    result.stem = std::filesystem::path(path).stem().string();
    // A fresh segmenter per image: the photos are unrelated, so no temporal model.
    vision::FloorSegmenter segmenter(options);
    const auto start = std::chrono::steady_clock::now();
    auto mask =
        args.reference ? vision::SegmentReference(*image, options) : segmenter.Segment(*image);
    result.ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (!mask) return MakeError(mask.error().code, "{}: {}", path, mask.error().message);
    if (!args.out_dir.empty()) {
      if (auto ok = WriteOut(args.out_dir, result.stem + ".png", *mask); !ok) return ok;
      if (args.overlay) {
        const cv::Mat overlay =
            args.reference ? vision::MakeOverlay(*image, *mask) : segmenter.LastDebug().overlay;
        if (auto ok = WriteOut(args.out_dir, result.stem + ".overlay.png", overlay); !ok) {
          return ok;
        }
      }
      if (args.debug && !args.reference) {
        const auto& d = segmenter.LastDebug();
        const std::pair<const char*, const cv::Mat*> extra[] = {{".moment.png", &d.moment},
                                                                {".contrast.png", &d.contrast},
                                                                {".tl.png", &d.threshold_l},
                                                                {".th.png", &d.threshold_h},
                                                                {".raw.png", &d.raw_mask}};
        for (const auto& [suffix, m] : extra) {
          if (auto ok = WriteOut(args.out_dir, result.stem + suffix, *m); !ok) return ok;
        }
      }
    }
    if (!args.score_masks.empty()) {
      const std::string truth_path =
          (std::filesystem::path(args.score_masks) / (result.stem + ".png")).string();
      auto truth = ReadGrayImage(truth_path);
      if (!truth) return tl::unexpected(truth.error());
      if (truth->size() != mask->size()) {
        return MakeError(ErrorCode::kInvalidArgument, "{}: mask is {}x{} but {} is {}x{}",
                         truth_path, truth->cols, truth->rows, path, mask->cols, mask->rows);
      }
      result.score = vision::ScoreMask(*mask, *truth);
    }
    results.push_back(result);
  }

  if (args.score_masks.empty() && !globals.json) return {};
  double iou = 0.0, precision = 0.0, recall = 0.0, ms = 0.0;
  for (const auto& r : results) {
    ms += r.ms;
    if (!r.score) continue;
    iou += r.score->iou;
    precision += r.score->precision;
    recall += r.score->recall;
  }
  const double n = results.empty() ? 1.0 : static_cast<double>(results.size());
  const bool scored = !args.score_masks.empty();
  if (globals.json) {
    nlohmann::json j;
    j["profile"] = options.profile;
    j["implementation"] = args.reference ? "reference" : "fast";
    j["images"] = nlohmann::json::array();
    for (const auto& r : results) {
      nlohmann::json e{{"name", r.stem}, {"ms", r.ms}};
      if (r.score) {
        e["iou"] = r.score->iou;
        e["precision"] = r.score->precision;
        e["recall"] = r.score->recall;
      }
      j["images"].push_back(e);
    }
    j["mean"] = {{"ms", ms / n}};
    if (scored) {
      j["mean"]["iou"] = iou / n;
      j["mean"]["precision"] = precision / n;
      j["mean"]["recall"] = recall / n;
    }
    std::printf("%s\n", JsonText(j, 2).c_str());
    return {};
  }
  std::printf("%-24s %7s %9s %7s %8s\n", "image", "iou", "precision", "recall", "ms");
  for (const auto& r : results) {
    std::printf("%-24s %7.3f %9.3f %7.3f %8.2f\n", r.stem.c_str(), r.score->iou, r.score->precision,
                r.score->recall, r.ms);
  }
  std::printf("%-24s %7.3f %9.3f %7.3f %8.2f\n", "mean", iou / n, precision / n, recall / n,
              ms / n);
  return {};
}

FLOORNAV_COMMAND(segment, "segment",
                 "Segment floor in images (paper §3): write masks, overlays, scores") {
  auto args = std::make_shared<SegmentArgs>();
  cmd.add_option("images", args->images, "input images (any format OpenCV reads)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd.add_option("--out-dir", args->out_dir, "write DIR/<stem>.png masks (255 floor, 0 not)");
  std::string profiles;
  for (const auto& name : vision::ProfileNames()) profiles += (profiles.empty() ? "" : ", ") + name;
  cmd.add_option("--profile", args->profile,
                 "segmentation profile: " + profiles + " (overrides vision.profile)");
  cmd.add_option("--model", args->model,
                 "the learned profile's ONNX model (overrides vision.model_path; default: " +
                     vision::DefaultFloorModelPath() + ")");
  cmd.add_flag("--overlay", args->overlay, "also write DIR/<stem>.overlay.png");
  cmd.add_flag("--debug", args->debug,
               "also write the moment, contrast, threshold and raw-mask images");
  cmd.add_option("--score-masks", args->score_masks,
                 "score against MASKDIR/<stem>.png ground truth (floor IoU, precision, recall)")
      ->check(CLI::ExistingDirectory);
  cmd.add_flag("--reference", args->reference,
               "use the straightforward OpenCV implementation (slow; for comparisons)");
  return [args](const GlobalOptions& globals) { return Run(*args, globals); };
}

}  // namespace
}  // namespace floornav::app
