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

 private:
  int fd_;
  std::string name_;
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
