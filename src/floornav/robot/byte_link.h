// A byte stream to a robot: a serial port, a pseudo-terminal or a socket. Reads never block
// longer than the timeout given, so drivers can be serviced from one loop.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>

#include "floornav/core/clock.h"
#include "floornav/core/error.h"

namespace floornav::robot {

class ByteLink {
 public:
  virtual ~ByteLink() = default;
  // Writes all of `bytes` or fails; never blocks past the link's write deadline (kTimeout).
  virtual Expected<void> Write(std::span<const std::uint8_t> bytes) = 0;
  // Reads what is available, waiting at most `timeout` for the first byte; 0 bytes on timeout.
  virtual Expected<std::size_t> Read(std::span<std::uint8_t> buffer, Duration timeout) = 0;
};

// A link over a file descriptor it owns (closed on destruction).
class FdByteLink final : public ByteLink {
 public:
  explicit FdByteLink(int fd, std::string name);
  ~FdByteLink() override;
  FdByteLink(const FdByteLink&) = delete;
  FdByteLink& operator=(const FdByteLink&) = delete;
  Expected<void> Write(std::span<const std::uint8_t> bytes) override;
  Expected<std::size_t> Read(std::span<std::uint8_t> buffer, Duration timeout) override;
  int fd() const { return fd_; }
  // How long one Write may wait for the device to take its bytes (default 200 ms: a P2OS
  // packet is 10 ms at 9600 baud, and the control loop runs at 10 Hz).
  void set_write_deadline(Duration deadline) { write_deadline_ = deadline; }
  Duration write_deadline() const { return write_deadline_; }

 private:
  int fd_;
  std::string name_;
  Duration write_deadline_ = std::chrono::milliseconds(200);
};

// Opens a serial device raw, 8N1, no flow control, at `baud` (9600, 19200, 38400, 57600,
// 115200). Errors: kNotFound (no such device), kIo (not a tty / cannot configure).
Expected<std::unique_ptr<FdByteLink>> OpenSerialPort(const std::string& device, int baud);
// Two connected in-process ends (a UNIX socket pair): what the simulator uses to put its P2OS
// emulator behind the real driver deterministically.
Expected<std::pair<std::unique_ptr<FdByteLink>, std::unique_ptr<FdByteLink>>> MakeLinkPair();
// A pseudo-terminal: the master end, and the slave device path a driver opens like a serial
// port (`floornav ... --robot p2os:/dev/pts/N`).
struct PseudoTerminal {
  std::unique_ptr<FdByteLink> master;
  std::string slave_path;
};
Expected<PseudoTerminal> OpenPseudoTerminal();

}  // namespace floornav::robot
