#include "floornav/vision/internal/learned_segmenter.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "floornav/vision/internal/stages.h"

namespace floornav::vision {

std::string DefaultFloorModelPath() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("FLOORNAV_FLOOR_MODEL"); env && *env) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed =
        exe.parent_path().parent_path() / "share" / "floornav" / "floor_segmenter.onnx";
    if (fs::exists(installed, ec)) return installed.string();
  }
  return FLOORNAV_DEFAULT_FLOOR_MODEL;
}

namespace internal {
namespace {

Expected<cv::dnn::Net> LoadNet(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return MakeError(ErrorCode::kNotFound,
                     "vision.model_path: the floor segmenter model '{}' does not exist", path);
  }
  try {
    cv::dnn::Net net = cv::dnn::readNetFromONNX(path);
    if (net.empty()) {
      return MakeError(ErrorCode::kParse, "vision.model_path: '{}' holds no network", path);
    }
    net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    return net;
  } catch (const cv::Exception& e) {
    return MakeError(
        ErrorCode::kParse,
        "vision.model_path: '{}' is not an ONNX model OpenCV's DNN module can load: {}", path,
        e.what());
  }
}

// OpenCV's thread count is process-wide: set for the duration of one forward pass.
class ScopedCvThreads {
 public:
  explicit ScopedCvThreads(int threads) : previous_(cv::getNumThreads()) {
    cv::setNumThreads(threads);
  }
  ~ScopedCvThreads() { cv::setNumThreads(previous_); }
  ScopedCvThreads(const ScopedCvThreads&) = delete;
  ScopedCvThreads& operator=(const ScopedCvThreads&) = delete;

 private:
  int previous_;
};

}  // namespace

double LogitOf(double p) { return std::log(p / (1.0 - p)); }

LearnedSegmenter::LearnedSegmenter(const SegmentationOptions& options) : options_(options) {
  const std::string path =
      options.model_path.empty() ? DefaultFloorModelPath() : options.model_path;
  auto net = LoadNet(path);
  if (net) {
    net_ = std::move(*net);
  } else {
    status_ = tl::unexpected(net.error());
  }
}

Expected<cv::Mat> LearnedSegmenter::Segment(const cv::Mat& image, DebugImages* debug) {
  if (!status_) return tl::unexpected(status_.error());
  auto input = PrepareInput(image);
  if (!input) return input;
  const cv::Mat& bgr = *input;
  const cv::Size network(options_.network_width_px, options_.network_height_px);
  if (bgr.size() == network) {
    input_ = bgr;
  } else {
    cv::resize(bgr, input_, network, 0, 0, cv::INTER_AREA);
  }
  cv::dnn::blobFromImage(input_, blob_, 1.0 / 255.0, cv::Size(), cv::Scalar(), false, false,
                         CV_32F);
  cv::Mat out;
  try {
    const ScopedCvThreads threads(options_.threads);
    net_.setInput(blob_);
    out = net_.forward();
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "vision: the floor network failed on a {}x{} frame: {}", bgr.cols, bgr.rows,
                     e.what());
  }
  if (out.dims != 4 || out.size[0] != 1 || out.size[1] != 1) {
    return MakeError(ErrorCode::kParse,
                     "vision.model_path: the floor network must output 1 x 1 x H x W logits");
  }
  const cv::Mat logits(out.size[2], out.size[3], CV_32F, out.ptr<float>());
  cv::resize(logits, logits_, bgr.size(), 0, 0, cv::INTER_LINEAR);
  cv::compare(logits_, LogitOf(options_.network_threshold), mask_, cv::CMP_GT);
  if (debug) {
    cv::Mat probability;
    cv::exp(-logits_, probability);
    probability = 1.0 / (1.0 + probability);
    probability.convertTo(debug->moment, CV_8U, 255.0);
    debug->contrast = bgr.clone();
    debug->threshold_l = cv::Mat(bgr.size(), CV_8UC1, cv::Scalar(0));
    debug->threshold_h = cv::Mat(bgr.size(), CV_8UC1, cv::Scalar(0));
    debug->raw_mask = mask_.clone();
    debug->overlay = MakeOverlay(bgr, mask_);
    debug->l_ref = 0.0;
    debug->h_ref_deg = 0.0;
  }
  return mask_.clone();
}

}  // namespace internal
}  // namespace floornav::vision
