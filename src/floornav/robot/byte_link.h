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
  // Writes all of `bytes` or fails; never blocks past the link's write deadline: kTimeout when
  // the device does not take the bytes in time (some may have been sent), kIo when it broke.
  virtual Expected<void> Write(std::span<const std::uint8_t> bytes) = 0;
  // Reads what is available, waiting at most `timeout` for the first byte; 0 bytes on timeout.
  // kIo when the device broke (vanished, the other end closed).
  virtual Expected<std::size_t> Read(std::span<std::uint8_t> buffer, Duration timeout) = 0;
  // How long one Write may wait for the device to take its bytes. Links whose writes never
  // wait ignore it.
  virtual void SetWriteDeadline(Duration /*deadline*/) {}
  // Opens the device again after it broke (a USB-serial adapter unplugged and plugged back in).
  // kUnsupported for a link that cannot (a socket, a pipe); kNotFound while the device is away.
  virtual Expected<void> Reopen() {
    return MakeError(ErrorCode::kUnsupported, "this link cannot be reopened");
  }
};

// A link over a file descriptor it owns (closed on destruction). Failures name what happened
// and what to check: the device vanished, the other end closed, a write that does not drain.
class FdByteLink final : public ByteLink {
 public:
  // `device`: the path the descriptor was opened from (a serial device), "" for a socket;
  // `baud` > 0: the device is a serial port at that rate, which Reopen() opens again.
  explicit FdByteLink(int fd, std::string name, std::string device = {}, int baud = 0);
  ~FdByteLink() override;
  FdByteLink(const FdByteLink&) = delete;
  FdByteLink& operator=(const FdByteLink&) = delete;
  Expected<void> Write(std::span<const std::uint8_t> bytes) override;
  Expected<std::size_t> Read(std::span<std::uint8_t> buffer, Duration timeout) override;
  // A serial port opened by OpenSerialPort reopens its device; others are kUnsupported. On
  // failure the link stays closed (reads and writes fail) until a Reopen succeeds.
  Expected<void> Reopen() override;
  int fd() const { return fd_; }
  // How long one Write may wait for the device to take its bytes (default 50 ms: a P2OS
  // command is about 10 ms at 9600 baud, and the control loop runs at 10 Hz).
  void SetWriteDeadline(Duration deadline) override { write_deadline_ = deadline; }
  Duration write_deadline() const { return write_deadline_; }

 private:
  Expected<std::size_t> Gone(int err) const;
  int fd_;
  std::string name_;
  std::string device_;
  int baud_;
  bool is_socket_ = false;
  Duration write_deadline_ = std::chrono::milliseconds(50);
};

// Opens a serial device raw, 8N1, no flow control, at `baud` (9600, 19200, 38400, 57600,
// 115200). Errors: kNotFound (no such device), kIo (permission denied, busy, not a tty, cannot
// configure), each saying what to check.
Expected<std::unique_ptr<FdByteLink>> OpenSerialPort(const std::string& device, int baud);
// The error for an open(2) of `device` that failed with `err`: what happened, what to do.
Error SerialOpenError(const std::string& device, int err);
// The error for a link that broke (read or poll failure `err`, 0 for a hang-up): whether the
// device node is still there tells a vanished adapter from a closed other end.
Error LinkBrokenError(const std::string& name, const std::string& device, int err);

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
