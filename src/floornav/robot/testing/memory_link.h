// In-memory byte links for tests: two connected ends whose faults a test sets directly, with no
// file descriptors and no real time (a write that "waits out its deadline" returns at once).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <span>
#include <utility>

#include "floornav/robot/byte_link.h"

namespace floornav::robot::testing {

class MemoryLink final : public ByteLink {
 public:
  // What reaches this end's inbox: `bytes` as the peer wrote them, to append to `inbox` (a fault
  // injector may drop, duplicate or damage them). Default: appended unchanged.
  using Filter =
      std::function<void(std::span<const std::uint8_t> bytes, std::deque<std::uint8_t>& inbox)>;
  // How many of `available` inbox bytes one Read returns (split reads; 0: none yet, the rest
  // arrives later); default all of them.
  using ReadSize = std::function<std::size_t(std::size_t available)>;

  Expected<void> Write(std::span<const std::uint8_t> bytes) override;
  Expected<std::size_t> Read(std::span<std::uint8_t> buffer, Duration timeout) override;
  void SetWriteDeadline(Duration deadline) override { write_deadline_ = deadline; }
  // Fails as a missing device while vanished; then the link works again with an empty inbox
  // (a reopened serial port starts flushed).
  Expected<void> Reopen() override;

  // Writes fail with kTimeout (a wedged adapter); reads still work.
  void set_wedged(bool wedged) { wedged_ = wedged; }
  // Reads, writes and Reopen fail as a vanished device. Ending it does not reopen the link: the
  // owner must call Reopen(), as with a replugged serial adapter.
  void set_vanished(bool vanished);
  void set_filter(Filter filter) { filter_ = std::move(filter); }
  void set_read_size(ReadSize read_size) { read_size_ = std::move(read_size); }
  std::size_t pending() const { return inbox_.size(); }
  Duration write_deadline() const { return write_deadline_; }
  long long writes() const { return writes_; }  // Write calls, failed ones included

 private:
  friend std::pair<std::unique_ptr<MemoryLink>, std::unique_ptr<MemoryLink>> MakeMemoryLinkPair();
  void Deliver(std::span<const std::uint8_t> bytes);

  MemoryLink* peer_ = nullptr;
  std::deque<std::uint8_t> inbox_;
  Filter filter_;
  ReadSize read_size_;
  Duration write_deadline_{0};
  bool wedged_ = false;
  bool vanished_ = false;
  bool closed_ = false;  // broke while vanished; open again after a Reopen
  long long writes_ = 0;
};

// Two connected ends; each must outlive the other's use (the test owns both).
std::pair<std::unique_ptr<MemoryLink>, std::unique_ptr<MemoryLink>> MakeMemoryLinkPair();

}  // namespace floornav::robot::testing
