// ROS map_server maps: a YAML file naming an image (PGM, PNG, ...), its resolution and origin.
//
// Loading follows map_server's rules: p = (255 - value) / 255 (or value / 255 with negate),
// occupied when p > occupied_thresh, free when p < free_thresh, unknown otherwise ("trinary"
// and "scale"); "raw" takes the values as 0..100 occupancy with 255 unknown. The image's first
// row is the top of the map; `origin` is the pose of the lower-left pixel. A non-zero origin
// yaw is refused (kUnsupported), never ignored.
// Saving writes trinary PGM (0 occupied, 254 free, 205 unknown) and its YAML as one pair: both
// to temporaries, the image renamed before the YAML, and the YAML records the image's size
// and checksum so a reader refuses a YAML whose image is not the one it was written with.
//
// "scale" mode: values between the thresholds are unknown in our trinary grid, and fully
// transparent pixels (PNG alpha 0) are unknown, as map_server does. PGM files (P5 binary, P2
// ASCII, 8 or 16 bit) are parsed here, so a header that disagrees with the data, a wrong magic
// number or a value above the maximum is a clear kParse error; other formats go through OpenCV.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <string_view>

#include "floornav/core/error.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::mapping {

struct RosMapMetadata {
  std::string image;  // as written in the YAML (relative to the YAML's folder)
  double resolution_m = 0.05;
  Pose2 origin;
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  std::string mode = "trinary";
  // floornav's pair keys (SaveRosMap writes them; other tools ignore them): when present the
  // image must have this size and this checksum (MapImageChecksum of the file's bytes).
  long long image_width = -1;
  long long image_height = -1;
  std::string image_checksum;
};

// Limits (core/limits.h, docs/limits.md): resolution kMinResolutionM..kMaxResolutionM, origin
// within kMaxCoordinateM, image at most kMaxMapSideCells per side and kMaxMapCells in all (its
// header checked before decoding), extent at most kMaxMapExtentM.
Expected<OccupancyGrid> LoadRosMap(const std::string& yaml_path);
// Also returns the metadata, for tools that need to write the map back the same way.
Expected<OccupancyGrid> LoadRosMap(const std::string& yaml_path, RosMapMetadata* metadata);
// The YAML text alone (`yaml_path` names it in errors).
Expected<RosMapMetadata> ParseRosMapYaml(const std::string& text, const std::string& yaml_path);
// The grid from the image's bytes (PGM P2/P5, or PNG / JPEG / BMP through OpenCV after their
// header's size is checked); `image_source` names the image (its extension matters: a .pgm must
// be a PGM). Refuses an image the YAML's pair keys do not describe.
Expected<OccupancyGrid> DecodeRosMapImage(const RosMapMetadata& metadata, std::string_view bytes,
                                          const std::string& image_source,
                                          const std::string& yaml_path);
// "fnv1a64:<16 hex digits>" of an image file's bytes (the YAML's image_checksum).
std::string MapImageChecksum(std::string_view bytes);
// Writes yaml_path and an image beside it named after the YAML's stem (map.yaml -> map.pgm).
// kInvalidArgument for an empty grid, a non-finite geometry or a name not ending in .yaml.
Expected<void> SaveRosMap(const OccupancyGrid& grid, const std::string& yaml_path);

// PGM codec: decoding gives CV_8UC1 (16-bit and other maximum values scaled to 0..255);
// `source` names the file in errors. Encoding writes binary P5 with maximum 255.
Expected<cv::Mat> DecodePgm(const std::string& bytes, const std::string& source);
std::string EncodePgm(const cv::Mat& image_8uc1);

}  // namespace floornav::mapping
