#include "floornav/core/progress.h"

#include <unistd.h>

#include <algorithm>

namespace floornav {

Progress::Progress(std::string label, long total, std::FILE* out, bool enabled)
    : label_(std::move(label)),
      total_(std::max(1L, total)),
      out_(out),
      enabled_(enabled && out != nullptr),
      tty_(out != nullptr && ::isatty(::fileno(out))),
      start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() {
  if (!finished_) Finish("stopped");
}

void Progress::Update(long done, const std::string& status) {
  done_ = std::clamp(done, 0L, total_);
  Draw(status);
}

void Progress::Finish(const std::string& status) {
  if (finished_) return;
  done_ = total_;
  finished_ = true;
  last_decile_ = -1;
  Draw(status);
  if (enabled_ && tty_) std::fputc('\n', out_);
}

void Progress::Draw(const std::string& status) {
  if (!enabled_) return;
  const double fraction = static_cast<double>(done_) / static_cast<double>(total_);
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (tty_) {
    constexpr int kWidth = 28;
    const int filled = static_cast<int>(fraction * kWidth);
    std::string bar(filled, '#');
    bar.resize(kWidth, ' ');
    std::fprintf(out_, "\r%s [%s] %3d%% %6.1f s %s\033[K", label_.c_str(), bar.c_str(),
                 static_cast<int>(fraction * 100.0), elapsed_s, status.c_str());
  } else {
    const int decile = static_cast<int>(fraction * 10.0);
    if (decile == last_decile_ && !finished_) return;
    last_decile_ = decile;
    std::fprintf(out_, "%s: %3d%% (%.1f s) %s\n", label_.c_str(), static_cast<int>(fraction * 100),
                 elapsed_s, status.c_str());
  }
  std::fflush(out_);
}

}  // namespace floornav
