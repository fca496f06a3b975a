// Test-only helpers (library floornav_testing): temporary folders and the shared real data.
#pragma once

#include <filesystem>
#include <string>

namespace floornav::testing {

// The shared real data folder (../shared/data beside the checkout), or FLOORNAV_SHARED_DATA
// from the environment when set.
std::filesystem::path SharedDataDir();
// SharedDataDir() / relative; tests call FLOORNAV_REQUIRE_DATA before reading it.
std::filesystem::path DataPath(const std::string& relative);
// True when CI=true is set in the environment: missing shared data is then a failure, so a
// renamed or unmounted data folder cannot silently turn the data tests off.
bool DataRequired();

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

// The one gate of every test that reads shared data: when the path does not exist, fails the
// current test under CI=true and skips it otherwise, naming the path it looked for.
#define FLOORNAV_REQUIRE_DATA(relative)                                                         \
  do {                                                                                          \
    const ::std::filesystem::path floornav_data_path = ::floornav::testing::DataPath(relative); \
    if (!::std::filesystem::exists(floornav_data_path)) {                                       \
      if (::floornav::testing::DataRequired()) {                                                \
        GTEST_FAIL() << "shared data not found (CI=true): " << floornav_data_path;              \
      }                                                                                         \
      GTEST_SKIP() << "shared data not found: " << floornav_data_path;                          \
    }                                                                                           \
  } while (false)
