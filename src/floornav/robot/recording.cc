#include "floornav/robot/recording.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "floornav/core/checked.h"
#include "floornav/core/file_util.h"
#include "floornav/core/json_text.h"
#include "floornav/core/limits.h"

namespace floornav::robot {
namespace {

using nlohmann::json;

json PoseJson(const Pose2& p) { return json::array({p.x, p.y, p.yaw_rad}); }

json MatrixJson(const Eigen::Matrix3d& m) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back(json::array({m(r, 0), m(r, 1), m(r, 2)}));
  return rows;
}

struct Reader {
  const std::string& where;
  Expected<void> status{};

  const json* Get(const json& j, const char* key, bool required = true) {
    if (!status) return nullptr;
    auto it = j.find(key);
    if (it == j.end()) {
      if (required) status = MakeError(ErrorCode::kParse, "{}: missing key '{}'", where, key);
      return nullptr;
    }
    return &*it;
  }
  double Number(const json& j, const char* key) {
    const json* v = Get(j, key);
    if (!v) return 0;
    if (!v->is_number() || !std::isfinite(v->get<double>())) {
      status = MakeError(ErrorCode::kParse, "{}: '{}' must be a finite number", where, key);
      return 0;
    }
    return v->get<double>();
  }
  // A finite number with |value| <= limit.
  double Bounded(const json& j, const char* key, double limit) {
    const double v = Number(j, key);
    if (!status) return 0;
    if (auto ok = CheckedMagnitude(v, key, limit); !ok) {
      status = MakeError(ErrorCode::kParse, "{}: {}", where, ok.error().message);
      return 0;
    }
    return v;
  }
  // An integer-valued field in 0..limit.
  int Count(const json& j, const char* key, int limit) {
    const double v = Number(j, key);
    if (!status) return 0;
    auto n = CheckedToInt(v, key, limit);
    if (!n) {
      status = MakeError(ErrorCode::kParse, "{}: {}", where, n.error().message);
      return 0;
    }
    if (*n < 0) {
      status = MakeError(ErrorCode::kParse, "{}: '{}' must not be negative, got {}", where, key, v);
      return 0;
    }
    return *n;
  }
  std::vector<double> Numbers(const json& j, const char* key, std::size_t n = 0,
                              std::size_t max_count = limits::kMaxSonarCount) {
    const json* v = Get(j, key);
    std::vector<double> out;
    if (!v) return out;
    if (!v->is_array()) {
      status = MakeError(ErrorCode::kParse, "{}: '{}' must be a list of numbers", where, key);
      return out;
    }
    if (v->size() > max_count) {
      status = MakeError(ErrorCode::kParse, "{}: '{}' has {} numbers, more than the limit of {}",
                         where, key, v->size(), max_count);
      return out;
    }
    for (const auto& e : *v) {
      if (!e.is_number() || !std::isfinite(e.get<double>())) {
        status = MakeError(ErrorCode::kParse, "{}: '{}' must hold finite numbers", where, key);
        return {};
      }
      out.push_back(e.get<double>());
    }
    if (n && out.size() != n) {
      status = MakeError(ErrorCode::kParse, "{}: '{}' must have {} numbers", where, key, n);
      return {};
    }
    return out;
  }
  // [x, y, yaw]: coordinates within limits::kMaxCoordinateM, the heading within kMaxYawRad.
  Pose2 PoseOf(const json& j, const char* key) {
    auto v = Numbers(j, key, 3);
    if (v.size() != 3) return {};
    if (std::abs(v[0]) > limits::kMaxCoordinateM || std::abs(v[1]) > limits::kMaxCoordinateM ||
        std::abs(v[2]) > limits::kMaxYawRad) {
      status = MakeError(ErrorCode::kParse,
                         "{}: '{}' = [{}, {}, {}] is outside the limits of +-{} m and +-{} rad",
                         where, key, v[0], v[1], v[2], limits::kMaxCoordinateM, limits::kMaxYawRad);
      return {};
    }
    return {v[0], v[1], v[2]};
  }
  std::string String(const json& j, const char* key, bool required = true) {
    const json* v = Get(j, key, required);
    if (!v) return {};
    if (!v->is_string()) {
      status = MakeError(ErrorCode::kParse, "{}: '{}' must be a string", where, key);
      return {};
    }
    return v->get<std::string>();
  }
  Eigen::Matrix3d Matrix(const json& j, const char* key) {
    Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
    const json* v = Get(j, key);
    if (!v) return m;
    if (!v->is_array() || v->size() != 3) {
      status = MakeError(ErrorCode::kParse, "{}: '{}' must be a 3x3 matrix (3 rows)", where, key);
      return m;
    }
    for (int r = 0; r < 3; ++r) {
      const json& row = (*v)[r];
      if (!row.is_array() || row.size() != 3) {
        status = MakeError(ErrorCode::kParse, "{}: '{}' row {} must have 3 numbers", where, key, r);
        return m;
      }
      for (int c = 0; c < 3; ++c) {
        if (!row[c].is_number() || !std::isfinite(row[c].get<double>())) {
          status = MakeError(ErrorCode::kParse, "{}: '{}' must hold finite numbers", where, key);
          return m;
        }
        m(r, c) = row[c].get<double>();
      }
    }
    return m;
  }
};

}  // namespace

std::string FrameToJson(const RecordedFrame& f) {
  json j;
  j["index"] = f.index;
  j["time_s"] = f.time_s;
  if (f.true_pose) j["true_pose"] = PoseJson(*f.true_pose);
  j["odom_pose"] = PoseJson(f.odom_pose);
  j["sonar_ranges_m"] = f.sonar_ranges_m;
  j["image"] = f.image;
  if (!f.labels.empty()) j["labels"] = f.labels;
  j["collisions"] = f.collisions;
  if (f.command) j["command"] = json::array({f.command->first, f.command->second});
  return JsonText(j);
}

Expected<RecordedFrame> FrameFromJson(const std::string& line, const std::string& where) {
  json j = json::parse(line, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    return MakeError(ErrorCode::kParse, "{}: not a JSON object", where);
  Reader r{where};
  RecordedFrame f;
  f.index = r.Count(j, "index", limits::kMaxRecordingFrames);
  f.time_s = r.Bounded(j, "time_s", limits::kMaxTimeS);
  if (j.contains("true_pose")) f.true_pose = r.PoseOf(j, "true_pose");
  f.odom_pose = r.PoseOf(j, "odom_pose");
  f.sonar_ranges_m = r.Numbers(j, "sonar_ranges_m");
  for (const double range : f.sonar_ranges_m) {
    if (r.status && std::abs(range) > limits::kMaxRangeM) {
      r.status =
          MakeError(ErrorCode::kParse, "{}: 'sonar_ranges_m' holds {} m, beyond the limit of {}",
                    where, range, limits::kMaxRangeM);
    }
  }
  f.image = r.String(j, "image");
  f.labels = r.String(j, "labels", false);
  if (j.contains("collisions"))
    f.collisions = r.Count(j, "collisions", limits::kMaxRecordingFrames);
  if (j.contains("command")) {
    const std::vector<double> c = r.Numbers(j, "command", 2);  // [linear_mps, angular_radps]
    if (c.size() == 2) f.command = std::make_pair(c[0], c[1]);
  }
  if (!r.status) return tl::unexpected(r.status.error());
  return f;
}

Expected<void> CheckInsideRecording(const RecordedFrame& frame, const std::string& where) {
  for (const auto& [key, path] : {std::pair<const char*, const std::string&>{"image", frame.image},
                                  {"labels", frame.labels}}) {
    const std::filesystem::path p(path);
    bool escapes = p.is_absolute() || path.find('\0') != std::string::npos;
    for (const auto& part : p) escapes = escapes || part == "..";
    if (escapes) {
      return MakeError(ErrorCode::kParse,
                       "{}: '{}' = '{}' must be a path inside the recording folder", where, key,
                       path);
    }
  }
  return {};
}

std::string HeaderToJson(const RecordingHeader& h) {
  json j;
  j["format_version"] = h.format_version;
  j["source"] = h.source;
  j["world"] = h.world;
  json cam;
  cam["width_px"] = h.camera.width_px;
  cam["height_px"] = h.camera.height_px;
  cam["H_image_floor"] = MatrixJson(h.camera.H_image_floor);
  cam["T_base_floor"] = PoseJson(h.camera.T_base_floor);
  if (h.camera.lens) {
    cam["K"] = MatrixJson(h.camera.lens->K);
    cam["distortion"] = h.camera.lens->distortion;
  }
  j["camera"] = cam;
  j["camera_options_yaml"] = h.camera_options_yaml;
  json sonars = json::array();
  for (const auto& p : h.sonar_poses) sonars.push_back(PoseJson(p));
  j["sonar_poses"] = sonars;
  j["sonar_max_range_m"] = h.sonar_max_range_m;
  return JsonText(j, 2) + "\n";
}

Expected<RecordingHeader> HeaderFromJson(const std::string& text, const std::string& where) {
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    return MakeError(ErrorCode::kParse, "{}: not a JSON object", where);
  Reader r{where};
  RecordingHeader h;
  h.format_version = r.Count(j, "format_version", 1000);
  if (r.status && h.format_version > kRecordingFormatVersion)
    return MakeError(ErrorCode::kUnsupported, "{}: format_version {} is newer than {}", where,
                     h.format_version, kRecordingFormatVersion);
  h.source = r.String(j, "source");
  h.world = r.String(j, "world", false);
  const json* cam = r.Get(j, "camera");
  if (cam) {
    const int w = r.Count(*cam, "width_px", limits::kMaxImageSidePx);
    const int ht = r.Count(*cam, "height_px", limits::kMaxImageSidePx);
    const Eigen::Matrix3d H = r.Matrix(*cam, "H_image_floor");
    const Pose2 T = r.PoseOf(*cam, "T_base_floor");
    if (r.status) {
      auto fc = camera::MakeFloorCamera(w, ht, H, T);
      if (!fc) return tl::unexpected(Annotate(fc.error(), where));
      h.camera = *fc;
      if (cam->contains("K")) {
        camera::LensModel lens;
        lens.K = r.Matrix(*cam, "K");
        lens.distortion = r.Numbers(*cam, "distortion", 0, 14);  // OpenCV's longest model
        h.camera.lens = lens;
      }
    }
  }
  h.camera_options_yaml = r.String(j, "camera_options_yaml", false);
  if (const json* s = r.Get(j, "sonar_poses", false)) {
    if (!s->is_array())
      return MakeError(ErrorCode::kParse, "{}: 'sonar_poses' must be a list", where);
    if (s->size() > limits::kMaxSonarCount) {
      return MakeError(ErrorCode::kParse,
                       "{}: 'sonar_poses' has {} entries, more than the limit of {}", where,
                       s->size(), limits::kMaxSonarCount);
    }
    for (const auto& p : *s) {
      json wrap;
      wrap["p"] = p;
      h.sonar_poses.push_back(r.PoseOf(wrap, "p"));
    }
  }
  if (j.contains("sonar_max_range_m"))
    h.sonar_max_range_m = r.Bounded(j, "sonar_max_range_m", limits::kMaxRangeM);
  if (!r.status) return tl::unexpected(r.status.error());
  return h;
}

Expected<RecordingWriter> RecordingWriter::Create(const std::string& dir,
                                                  const RecordingHeader& header) {
  for (const std::string sub : {"", "/frames", "/labels"}) {
    if (auto ok = EnsureDirectory(dir + sub); !ok) return tl::unexpected(ok.error());
  }
  if (auto ok = WriteFileAtomic(dir + "/recording.json", HeaderToJson(header)); !ok)
    return tl::unexpected(ok.error());
  const std::string frames = dir + "/frames.jsonl";
  if (auto ok = WriteFileAtomic(frames, ""); !ok) return tl::unexpected(ok.error());
  const int fd = ::open(frames.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0) {
    return MakeError(ErrorCode::kIo, "{}: cannot open for appending: {}", frames,
                     std::strerror(errno));
  }
  return RecordingWriter(dir, fd);
}

Expected<void> RecordingWriter::Append(const RecordedFrame& frame) {
  const std::string path = dir_ + "/frames.jsonl";
  if (fd_ < 0) return MakeError(ErrorCode::kIo, "{}: the writer is closed", path);
  const std::string line = FrameToJson(frame) + "\n";
  // One write() for the whole line; a short write (disk full, signal) continues, and the newline
  // goes last, so an interrupted line is never terminated.
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      return MakeError(ErrorCode::kIo, "{}: write failed: {}", path,
                       n < 0 ? std::strerror(errno) : "no progress");
    }
    done += static_cast<std::size_t>(n);
  }
  return {};
}

Expected<void> RecordingWriter::Close() {
  if (fd_ < 0) return {};
  const int fd = fd_;
  fd_ = -1;
  const bool synced = ::fsync(fd) == 0;
  const bool closed = ::close(fd) == 0;
  if (!synced || !closed)
    return MakeError(ErrorCode::kIo, "{}/frames.jsonl: flush to disk failed", dir_);
  return {};
}

RecordingWriter::~RecordingWriter() { (void)Close(); }

RecordingWriter::RecordingWriter(RecordingWriter&& other) noexcept
    : dir_(std::move(other.dir_)), fd_(other.fd_) {
  other.fd_ = -1;
}

RecordingWriter& RecordingWriter::operator=(RecordingWriter&& other) noexcept {
  if (this != &other) {
    (void)Close();
    dir_ = std::move(other.dir_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

std::string RecordingWriter::FramePath(int index) {
  return fmt::format("frames/{:06d}.png", index);
}
std::string RecordingWriter::LabelPath(int index) {
  return fmt::format("labels/{:06d}.png", index);
}

Expected<Recording> ReadRecording(const std::string& dir) {
  Recording rec;
  rec.dir = dir;
  const std::string header_path = dir + "/recording.json";
  auto text = ReadFile(header_path);
  if (!text) return tl::unexpected(text.error());
  auto header = HeaderFromJson(*text, header_path);
  if (!header) return tl::unexpected(header.error());
  rec.header = std::move(*header);
  const std::string frames_path = dir + "/frames.jsonl";
  auto frames = ReadFile(frames_path);
  if (!frames) return tl::unexpected(frames.error());
  // An unterminated last line is a write still in progress or cut short: not a frame yet.
  const std::size_t end = frames->rfind('\n');
  frames->resize(end == std::string::npos ? 0 : end + 1);
  std::istringstream in(*frames);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (rec.frames.size() >= static_cast<std::size_t>(limits::kMaxRecordingFrames)) {
      return MakeError(ErrorCode::kParse, "{}: more than the limit of {} frames", frames_path,
                       limits::kMaxRecordingFrames);
    }
    const std::string where = fmt::format("{}:{}", frames_path, n);
    auto f = FrameFromJson(line, where);
    if (!f) return tl::unexpected(f.error());
    if (auto inside = CheckInsideRecording(*f, where); !inside)
      return tl::unexpected(inside.error());
    rec.frames.push_back(std::move(*f));
  }
  return rec;
}

}  // namespace floornav::robot
