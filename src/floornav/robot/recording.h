// Recording folders: what `floornav record` writes (simulator) and the real robot's recorder
// writes too, and what mapping and replay read. The format belongs to the robot, not to the
// simulator, so reading a real robot's recording needs no simulator. Format:
// docs/recording-format.md.
//
//   DIR/recording.json    header: format version, world name, camera options, the true
//                         FloorCamera (H_image_floor, T_base_floor), image size
//   DIR/frames.jsonl      one JSON object per line, one per frame (RecordedFrame)
//   DIR/frames/NNNNNN.png camera images; DIR/labels/NNNNNN.png ground-truth labels (sim only)
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::robot {

inline constexpr int kRecordingFormatVersion = 1;

struct RecordingHeader {
  int format_version = kRecordingFormatVersion;
  std::string source = "sim";       // "sim" or "robot"
  std::string world;                // world name (sim) or free text
  camera::FloorCamera camera;       // the true (sim) or calibrated (robot) floor camera
  std::string camera_options_yaml;  // SimCameraOptions as YAML text (sim), may be empty
  std::vector<Pose2> sonar_poses;   // transducer poses in base_link
  double sonar_max_range_m = 5.0;
};

struct RecordedFrame {
  int index = 0;
  double time_s = 0.0;
  std::optional<Pose2> true_pose;  // world frame, sim only
  Pose2 odom_pose;                 // T_odom_base from the robot's odometry
  std::vector<double> sonar_ranges_m;
  std::string image;   // path relative to the recording folder
  std::string labels;  // relative path of the ground-truth label PNG, "" if none
  int collisions = 0;  // sim: collision count so far
  // The velocity command sent to the base in this frame's control cycle (linear m/s, angular
  // rad/s); absent in recordings made by `floornav record` before commands were recorded.
  std::optional<std::pair<double, double>> command;
};

// Writes the header atomically, then appends to frames.jsonl: each frame line goes to the file
// in one write() of the whole line with its newline, so the cost per frame does not grow with
// the recording, and a reader (ReadRecording ignores an unterminated last line) never sees a
// half-written line, even after a crash. Close() (or the destructor) fsyncs the file.
class RecordingWriter {
 public:
  // Creates DIR, DIR/frames and DIR/labels, the header and an empty frames.jsonl. kIo on failure.
  static Expected<RecordingWriter> Create(const std::string& dir, const RecordingHeader& header);
  // Appends one frame line (the images are written by the caller; see FramePath()).
  Expected<void> Append(const RecordedFrame& frame);
  // Flushes frames.jsonl to disk and closes it; Append afterwards fails. Idempotent.
  Expected<void> Close();
  ~RecordingWriter();
  RecordingWriter(RecordingWriter&& other) noexcept;
  RecordingWriter& operator=(RecordingWriter&& other) noexcept;
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;
  // "frames/000042.png" and "labels/000042.png".
  static std::string FramePath(int index);
  static std::string LabelPath(int index);
  const std::string& dir() const { return dir_; }

 private:
  RecordingWriter(std::string dir, int fd) : dir_(std::move(dir)), fd_(fd) {}
  std::string dir_;
  int fd_ = -1;  // frames.jsonl, opened for appending
};

struct Recording {
  std::string dir;
  RecordingHeader header;
  std::vector<RecordedFrame> frames;
};

// Reads DIR/recording.json and DIR/frames.jsonl. Errors name the file and line: kNotFound,
// kParse (bad JSON, missing keys, non-finite numbers), kUnsupported (newer format version).
// A last line without its newline (a write cut short by a crash) is ignored.
Expected<Recording> ReadRecording(const std::string& dir);

// kParse unless the frame's image and label paths stay inside a recording folder (relative, no
// ".."); ReadRecording checks every frame. Other containers (MCAP) name images otherwise.
Expected<void> CheckInsideRecording(const RecordedFrame& frame, const std::string& where);

// JSON text of one frame line / the header (for tools and tests).
std::string FrameToJson(const RecordedFrame& frame);
Expected<RecordedFrame> FrameFromJson(const std::string& line, const std::string& where);
std::string HeaderToJson(const RecordingHeader& header);
Expected<RecordingHeader> HeaderFromJson(const std::string& text, const std::string& where);

}  // namespace floornav::robot
