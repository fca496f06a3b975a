// A progress display for long work. On a terminal it redraws one line ("label [#####   ] 52%
// 3.1 s"); elsewhere (CI, pipes) it prints a line at every 10% so logs stay short. It writes to
// stderr, never stdout, and can be silenced.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace floornav {

class Progress {
 public:
  // total: the number of steps; out: where to draw (stderr by default).
  Progress(std::string label, long total, std::FILE* out = stderr, bool enabled = true);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void Update(long done, const std::string& status = "");
  void Finish(const std::string& status = "done");

 private:
  void Draw(const std::string& status);

  std::string label_;
  long total_;
  long done_ = 0;
  std::FILE* out_;
  bool enabled_;
  bool tty_;
  bool finished_ = false;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace floornav
