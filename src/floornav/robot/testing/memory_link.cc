#include "floornav/robot/testing/memory_link.h"

#include <algorithm>
#include <chrono>

namespace floornav::robot::testing {

std::pair<std::unique_ptr<MemoryLink>, std::unique_ptr<MemoryLink>> MakeMemoryLinkPair() {
  auto a = std::make_unique<MemoryLink>();
  auto b = std::make_unique<MemoryLink>();
  a->peer_ = b.get();
  b->peer_ = a.get();
  return {std::move(a), std::move(b)};
}

void MemoryLink::set_vanished(bool vanished) {
  vanished_ = vanished;
  if (vanished) closed_ = true;
}

Expected<void> MemoryLink::Write(std::span<const std::uint8_t> bytes) {
  ++writes_;
  if (closed_) return tl::unexpected(LinkBrokenError("memory-link", "/dev/floornav-gone", 0));
  if (wedged_)
    return MakeError(
        ErrorCode::kTimeout, "memory-link: write did not complete within {} ms",
        std::chrono::duration_cast<std::chrono::milliseconds>(write_deadline_).count());
  peer_->Deliver(bytes);
  return {};
}

void MemoryLink::Deliver(std::span<const std::uint8_t> bytes) {
  if (closed_) return;  // nobody listens on a vanished device
  if (filter_) {
    filter_(bytes, inbox_);
  } else {
    inbox_.insert(inbox_.end(), bytes.begin(), bytes.end());
  }
}

Expected<std::size_t> MemoryLink::Read(std::span<std::uint8_t> buffer, Duration) {
  if (closed_) return tl::unexpected(LinkBrokenError("memory-link", "/dev/floornav-gone", 0));
  std::size_t n = std::min(buffer.size(), inbox_.size());
  if (read_size_ && n > 0) n = std::min(read_size_(n), n);
  std::copy_n(inbox_.begin(), n, buffer.begin());
  inbox_.erase(inbox_.begin(), inbox_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

Expected<void> MemoryLink::Reopen() {
  if (vanished_) return MakeError(ErrorCode::kNotFound, "memory-link: no such serial device");
  closed_ = false;
  inbox_.clear();
  return {};
}

}  // namespace floornav::robot::testing
