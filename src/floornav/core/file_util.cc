#include "floornav/core/file_util.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

namespace floornav {
namespace fs = std::filesystem;

Expected<std::string> ReadFile(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return MakeError(ErrorCode::kNotFound, "{}: no such file", path);
  if (fs::is_directory(path, ec)) return MakeError(ErrorCode::kIo, "{}: is a directory", path);
  std::ifstream in(path, std::ios::binary);
  if (!in) return MakeError(ErrorCode::kIo, "{}: cannot open: {}", path, std::strerror(errno));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return MakeError(ErrorCode::kIo, "{}: read failed", path);
  return text;
}

namespace {
std::string TempPathFor(const std::string& path) {
  const fs::path target(path);
  // The temporary keeps the extension so that format-by-extension writers still work.
  static thread_local std::mt19937_64 rng(static_cast<std::uint64_t>(::getpid()) * 7919u);
  const std::string stem = target.stem().string();
  const std::string tag = std::to_string(rng() % 1000000000ull);
  return (target.parent_path() / ("." + stem + ".tmp" + tag + target.extension().string()))
      .string();
}
}  // namespace

Expected<void> WriteViaTempFile(const std::string& path,
                                const std::function<bool(const std::string&)>& write) {
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec)) {
    return MakeError(ErrorCode::kNotFound, "{}: directory {} does not exist", path,
                     parent.string());
  }
  const std::string temp = TempPathFor(path);
  if (!write(temp)) {
    fs::remove(temp, ec);
    return MakeError(ErrorCode::kIo, "{}: write failed", path);
  }
  // Flush to disk before the rename so a crash cannot leave an empty file under the real name.
  if (int fd = ::open(temp.c_str(), O_RDONLY); fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  fs::rename(temp, path, ec);
  if (ec) {
    fs::remove(temp, ec);
    return MakeError(ErrorCode::kIo, "{}: cannot rename temporary file into place", path);
  }
  return {};
}

Expected<void> WriteFileAtomic(const std::string& path, std::string_view contents) {
  return WriteViaTempFile(path, [&](const std::string& temp) {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) return false;
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    return static_cast<bool>(out);
  });
}

Expected<void> EnsureDirectory(const std::string& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec || !fs::is_directory(path, ec)) {
    return MakeError(ErrorCode::kIo, "{}: cannot create directory", path);
  }
  return {};
}

}  // namespace floornav
