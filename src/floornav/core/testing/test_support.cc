#include "floornav/core/testing/test_support.h"

#include <unistd.h>

#include <cstdlib>
#include <random>
#include <string_view>

namespace floornav::testing {

std::filesystem::path SharedDataDir() {
  if (const char* env = std::getenv("FLOORNAV_SHARED_DATA")) return env;
  return FLOORNAV_SHARED_DATA_DIR;
}

std::filesystem::path DataPath(const std::string& relative) { return SharedDataDir() / relative; }

bool DataRequired() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string_view(ci) == "true";
}

TempDir::TempDir() {
  std::random_device unused_entropy_is_fine_for_names;
  std::mt19937_64 rng(static_cast<std::uint64_t>(::getpid()) ^
                      (static_cast<std::uint64_t>(unused_entropy_is_fine_for_names()) << 20));
  for (int attempt = 0; attempt < 100; ++attempt) {
    auto candidate = std::filesystem::temp_directory_path() /
                     ("floornav-test-" + std::to_string(rng() % 1000000000000ull));
    std::error_code ec;
    if (std::filesystem::create_directory(candidate, ec)) {
      path_ = candidate;
      return;
    }
  }
  std::abort();
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace floornav::testing
