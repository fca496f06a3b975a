// A recording to re-run the pipeline on, from either format: a recording folder
// (docs/recording-format.md, robot/recording.h) or an MCAP file recorded with its inputs
// (recording_channels.h: `floornav record --mcap`, `floornav mission --mcap`). `floornav replay`
// and `floornav map` read both through this.
//
//   auto source = RecordingSource::Open("run.mcap");      // or a folder
//   (*source)->header(); (*source)->frames();               // the lines, without their images
//   (*source)->ForEachFrame([](std::size_t k, const robot::RecordedFrame& f, const FrameImages& im)
//       -> Expected<bool> { auto bgr = im.Camera(); ...; return true; });
//
// An MCAP file is read through McapReader (every CRC checked, every length bounded); one that
// was never finished (PATH.part of a killed run) is read up to its last whole chunk.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/robot/recording.h"

namespace floornav::foxglove {

// Limits on an MCAP recording's inputs (the MCAP records themselves: McapReaderLimits).
struct RecordingSourceLimits {
  std::size_t max_frames = 1'000'000;
  std::size_t max_frame_json_bytes = 1u << 20;  // one frame line or the header
};

// One frame's images, decoded on demand (a caller skipping frames pays nothing for them).
class FrameImages {
 public:
  // The camera image as 8-bit BGR. Errors name the file (and the frame for MCAP): kNotFound,
  // kParse (not an image, not the recording's image size).
  virtual Expected<cv::Mat> Camera() const = 0;
  // The ground-truth label image as stored (8-bit grey, recording-format.md); kInvalidArgument
  // when the frame has none.
  virtual Expected<cv::Mat> Labels() const = 0;

 protected:
  ~FrameImages() = default;
};

class RecordingSource {
 public:
  // A folder, or a file (MCAP: its magic). Errors name the path: kNotFound, kParse (a damaged
  // file, an MCAP file without floornav's input channels, a frame line without its image),
  // kUnsupported (a newer format version).
  static Expected<std::unique_ptr<RecordingSource>> Open(const std::string& path,
                                                         RecordingSourceLimits limits = {});
  virtual ~RecordingSource() = default;

  const std::string& path() const { return path_; }
  const robot::RecordingHeader& header() const { return header_; }
  // The frame lines in order. For MCAP `image` and `labels` hold the topics of the images.
  const std::vector<robot::RecordedFrame>& frames() const { return frames_; }
  // "folder" or "mcap" (or "unfinished mcap").
  virtual std::string_view kind() const = 0;

  using FrameVisitor = std::function<Expected<bool>(
      std::size_t index, const robot::RecordedFrame& frame, const FrameImages& images)>;
  // Every frame of frames() in order; stops when the visitor returns false or an error (which
  // is returned).
  virtual Expected<void> ForEachFrame(const FrameVisitor& visit) const = 0;

 protected:
  std::string path_;
  robot::RecordingHeader header_;
  std::vector<robot::RecordedFrame> frames_;
};

// True when the file at `path` starts with the MCAP magic.
bool IsMcapFile(const std::string& path);

}  // namespace floornav::foxglove
