// Test-only helpers (library floornav_testing): temporary folders and the shared real data.
#pragma once

#include <filesystem>
#include <string>

namespace floornav::testing {

// The shared real data folder (../shared/data beside the checkout), or FLOORNAV_SHARED_DATA
// from the environment when set.
std::filesystem::path SharedDataDir();
// SharedDataDir() / relative; tests use FLOORNAV_REQUIRE_DATA to skip when it is absent.
std::filesystem::path DataPath(const std::string& relative);

// A fresh, empty temporary directory, removed when the object goes out of scope.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

}  // namespace floornav::testing

// Skips the current test, with a message, when a shared data path does not exist.
#define FLOORNAV_REQUIRE_DATA(relative)                                                     \
  do {                                                                                      \
    if (!std::filesystem::exists(::floornav::testing::DataPath(relative))) {                \
      GTEST_SKIP() << "shared data not found: " << ::floornav::testing::DataPath(relative); \
    }                                                                                       \
  } while (false)
