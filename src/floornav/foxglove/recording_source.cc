#include "floornav/foxglove/recording_source.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "floornav/core/image_io.h"
#include "floornav/foxglove/internal/mcap_bytes.h"
#include "floornav/foxglove/mcap_reader.h"
#include "floornav/foxglove/recording_channels.h"

namespace floornav::foxglove {
namespace {

namespace fs = std::filesystem;

// ---- a recording folder ----------------------------------------------------------------------

class FolderImages final : public FrameImages {
 public:
  FolderImages(const std::string& dir, const robot::RecordedFrame& frame)
      : dir_(dir), frame_(frame) {}
  Expected<cv::Mat> Camera() const override {
    if (frame_.image.empty())
      return MakeError(ErrorCode::kInvalidArgument, "{}: frame {} has no image", dir_,
                       frame_.index);
    return ReadColorImage((fs::path(dir_) / frame_.image).string());
  }
  Expected<cv::Mat> Labels() const override {
    if (frame_.labels.empty())
      return MakeError(ErrorCode::kInvalidArgument, "{}: frame {} has no label image", dir_,
                       frame_.index);
    return ReadGrayImage((fs::path(dir_) / frame_.labels).string());
  }

 private:
  const std::string& dir_;
  const robot::RecordedFrame& frame_;
};

class FolderSource final : public RecordingSource {
 public:
  static Expected<std::unique_ptr<RecordingSource>> Open(const std::string& dir) {
    auto rec = robot::ReadRecording(dir);
    if (!rec) return tl::unexpected(rec.error());
    auto source = std::unique_ptr<FolderSource>(new FolderSource());
    source->path_ = dir;
    source->header_ = std::move(rec->header);
    source->frames_ = std::move(rec->frames);
    return source;
  }
  std::string_view kind() const override { return "folder"; }
  Expected<void> ForEachFrame(const FrameVisitor& visit) const override {
    for (std::size_t k = 0; k < frames_.size(); ++k) {
      auto go = visit(k, frames_[k], FolderImages(path_, frames_[k]));
      if (!go) return tl::unexpected(go.error());
      if (!*go) break;
    }
    return {};
  }

 private:
  FolderSource() = default;
};

// ---- an MCAP file ----------------------------------------------------------------------------

// A png foxglove.CompressedImage payload decoded with `flags` (the folder reader's decoding).
Expected<cv::Mat> DecodePngMessage(std::string_view payload, const std::string& where) {
  auto bytes = DecodeCompressedImage(payload, where);
  if (!bytes) return tl::unexpected(bytes.error());
  if (bytes->format != "png") {
    return MakeError(ErrorCode::kParse, "{}: image format '{}', a replay needs the lossless png",
                     where, bytes->format);
  }
  return DecodeImage(bytes->data, where, cv::IMREAD_UNCHANGED);
}

class McapImages final : public FrameImages {
 public:
  McapImages(std::string_view image, std::string_view labels, std::string where)
      : image_(image), labels_(labels), where_(std::move(where)) {}
  Expected<cv::Mat> Camera() const override {
    if (image_.empty()) return MakeError(ErrorCode::kInvalidArgument, "{} has no image", where_);
    auto image = DecodePngMessage(image_, where_ + " image");
    if (!image) return image;
    return ToBgr8(*image, where_ + " image");
  }
  Expected<cv::Mat> Labels() const override {
    if (labels_.empty())
      return MakeError(ErrorCode::kInvalidArgument, "{} has no label image", where_);
    auto labels = DecodePngMessage(labels_, where_ + " labels");
    if (!labels) return labels;
    if (labels->type() != CV_8UC1) {
      return MakeError(ErrorCode::kParse, "{} labels: expected an 8-bit grey image", where_);
    }
    return labels;
  }

 private:
  std::string_view image_, labels_;
  std::string where_;
};

class McapSource final : public RecordingSource {
 public:
  static Expected<std::unique_ptr<RecordingSource>> Open(const std::string& path,
                                                         RecordingSourceLimits limits) {
    auto source = std::unique_ptr<McapSource>(new McapSource());
    source->path_ = path;
    source->limits_ = limits;
    source->unfinished_ = path.ends_with(".part");
    auto reader = source->unfinished_ ? McapReader::OpenUnfinished(path) : McapReader::Open(path);
    if (!reader) return tl::unexpected(reader.error());
    source->reader_ = std::move(*reader);
    if (auto ok = source->FindChannels(); !ok) return tl::unexpected(ok.error());
    if (auto ok = source->ReadLines(); !ok) return tl::unexpected(ok.error());
    return source;
  }
  std::string_view kind() const override { return unfinished_ ? "unfinished mcap" : "mcap"; }

  Expected<void> ForEachFrame(const FrameVisitor& visit) const override {
    std::string image, labels;  // the payloads since the last frame line
    std::size_t k = 0;
    Expected<void> status;
    auto on_message = [&](const McapMessage& m) -> bool {
      if (m.channel_id == image_channel_) {
        image.assign(m.data);
      } else if (m.channel_id == labels_channel_) {
        labels.assign(m.data);
      } else if (m.channel_id == frame_channel_) {
        if (k >= frames_.size()) return false;  // lines past the first read (cannot happen)
        const robot::RecordedFrame& f = frames_[k];
        const std::string where = fmt::format("{}: frame {}", path_, f.index);
        auto go = visit(k, f,
                        McapImages(f.image.empty() ? std::string_view() : image,
                                   f.labels.empty() ? std::string_view() : labels, where));
        ++k;
        image.clear();
        labels.clear();
        if (!go) {
          status = tl::unexpected(go.error());
          return false;
        }
        return *go;
      }
      return true;
    };
    if (auto ok = reader_->ForEachMessage(on_message); !ok) return ok;
    return status;
  }

 private:
  McapSource() = default;

  Expected<void> FindChannels() {
    std::uint16_t legacy_image_channel = 0;
    for (const auto& [id, channel] : reader_->summary().channels) {
      if (channel.topic == kRecordingTopic) header_channel_ = id;
      if (channel.topic == kLegacyRawImageTopic) legacy_image_channel = id;
      if (channel.topic == kCameraImageTopic) image_channel_ = id;
      if (channel.topic == kLabelsTopic) labels_channel_ = id;
      if (channel.topic == kFrameTopic) frame_channel_ = id;
    }
    if (legacy_image_channel != 0) {
      image_channel_ = legacy_image_channel;
      image_topic_ = kLegacyRawImageTopic;
    }
    if (header_channel_ == 0 || frame_channel_ == 0) {
      return MakeError(ErrorCode::kParse,
                       "{}: no {} and {} channels: not recorded with its inputs (`floornav "
                       "record --mcap` and `floornav mission --mcap` record them)",
                       path_, kRecordingTopic, kFrameTopic);
    }
    return {};
  }

  std::string Where(const McapMessage& m, std::string_view topic) const {
    return fmt::format("{}: {} message {} (log time {:.3f} s)", path_, topic, m.sequence,
                       static_cast<double>(m.log_time_ns) * 1e-9);
  }

  // The header and every frame line (images skipped), checked: one header before any frame, a
  // line's images before it, the limits.
  Expected<void> ReadLines() {
    bool have_header = false;
    std::size_t images = 0, labels = 0;
    Expected<void> status;
    auto fail = [&](tl::unexpected<Error> e) {
      status = std::move(e);
      return false;
    };
    auto on_message = [&](const McapMessage& m) -> bool {
      if (m.channel_id == image_channel_) ++images;
      if (m.channel_id == labels_channel_) ++labels;
      if (m.channel_id != header_channel_ && m.channel_id != frame_channel_) return true;
      const std::string_view topic =
          m.channel_id == header_channel_ ? kRecordingTopic : kFrameTopic;
      const std::string where = Where(m, topic);
      if (m.data.size() > limits_.max_frame_json_bytes) {
        return fail(MakeError(ErrorCode::kParse, "{}: {} bytes exceed the limit of {}", where,
                              m.data.size(), limits_.max_frame_json_bytes));
      }
      if (m.channel_id == header_channel_) {
        if (have_header) return fail(MakeError(ErrorCode::kParse, "{}: a second header", where));
        auto header = robot::HeaderFromJson(std::string(m.data), where);
        if (!header) return fail(tl::unexpected(header.error()));
        header_ = std::move(*header);
        have_header = true;
        return true;
      }
      if (!have_header)
        return fail(
            MakeError(ErrorCode::kParse, "{}: a frame before the recording's header", where));
      if (frames_.size() >= limits_.max_frames) {
        return fail(MakeError(ErrorCode::kParse, "{}: more than the limit of {} frames", where,
                              limits_.max_frames));
      }
      auto frame = robot::FrameFromJson(std::string(m.data), where);
      if (!frame) return fail(tl::unexpected(frame.error()));
      if (!frame->image.empty() && (frame->image != image_topic_ || images == 0)) {
        return fail(MakeError(ErrorCode::kParse, "{}: frame {} has no {} image before it", where,
                              frame->index, image_topic_));
      }
      if (!frame->labels.empty() && (frame->labels != kLabelsTopic || labels == 0)) {
        return fail(MakeError(ErrorCode::kParse, "{}: frame {} has no {} image before it", where,
                              frame->index, kLabelsTopic));
      }
      images = labels = 0;
      frames_.push_back(std::move(*frame));
      return true;
    };
    if (auto ok = reader_->ForEachMessage(on_message); !ok) return ok;
    if (!status) return status;
    if (!have_header)
      return MakeError(ErrorCode::kParse, "{}: no recording header ({} message)", path_,
                       kRecordingTopic);
    return {};
  }

  RecordingSourceLimits limits_;
  bool unfinished_ = false;
  std::unique_ptr<McapReader> reader_;
  std::uint16_t header_channel_ = 0, image_channel_ = 0, labels_channel_ = 0, frame_channel_ = 0;
  std::string_view image_topic_ = kCameraImageTopic;  // the lossless frames' topic
};

}  // namespace

bool IsMcapFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, sizeof magic);
  return in.gcount() == sizeof magic && std::string_view(magic, sizeof magic) == mcap::kMagic;
}

Expected<std::unique_ptr<RecordingSource>> RecordingSource::Open(const std::string& path,
                                                                 RecordingSourceLimits limits) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return FolderSource::Open(path);
  if (!fs::exists(path, ec)) return MakeError(ErrorCode::kNotFound, "{}: no such recording", path);
  if (!IsMcapFile(path)) {
    return MakeError(ErrorCode::kParse,
                     "{}: neither a recording folder nor an MCAP file (no MCAP magic)", path);
  }
  return McapSource::Open(path, limits);
}

}  // namespace floornav::foxglove
