#include "floornav/robot/byte_link.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace floornav::robot {

FdByteLink::FdByteLink(int fd, std::string name, std::string device, int baud)
    : fd_(fd), name_(std::move(name)), device_(std::move(device)), baud_(baud) {
  struct stat st {};
  is_socket_ = ::fstat(fd_, &st) == 0 && S_ISSOCK(st.st_mode);
}

Error SerialOpenError(const std::string& device, int err) {
  switch (err) {
    case ENOENT:
    case ENODEV:
    case ENXIO:
      return Error{ErrorCode::kNotFound,
                   fmt::format("{}: no such serial device: is the robot's USB-serial adapter "
                               "plugged in? (`ls /dev/ttyUSB* /dev/ttyACM*` lists those present)",
                               device)};
    case EACCES:
    case EPERM:
      return Error{ErrorCode::kIo,
                   fmt::format("{}: permission denied: add yourself to the group that owns it "
                               "(`ls -l {}`, usually dialout: `sudo usermod -aG dialout $USER`, "
                               "then log out and in again)",
                               device, device)};
    case EBUSY:
      return Error{ErrorCode::kIo,
                   fmt::format("{}: busy: another program holds the port (`fuser -v {}` names "
                               "it; stop it, or ModemManager)",
                               device, device)};
    default:
      return Error{ErrorCode::kIo, fmt::format("{}: cannot open: {}", device, std::strerror(err))};
  }
}

Error LinkBrokenError(const std::string& name, const std::string& device, int err) {
  std::error_code ec;
  if (!device.empty() && !std::filesystem::exists(device, ec))
    return Error{ErrorCode::kIo,
                 fmt::format("{}: the device vanished (the USB-serial adapter was unplugged or "
                             "lost power): plug it back in and check its name, it may come back "
                             "as another /dev/ttyUSB*",
                             name)};
  const std::string why = err != 0 ? fmt::format(" ({})", std::strerror(err)) : "";
  return Error{ErrorCode::kIo,
               fmt::format("{}: the other end closed the link{}: the adapter or the robot's "
                           "serial port went away, or the program on the other end (a robot "
                           "simulator) exited; check the cable and the adapter",
                           name, why)};
}

Expected<std::size_t> FdByteLink::Gone(int err) const {
  return tl::unexpected(LinkBrokenError(name_, device_, err));
}

FdByteLink::~FdByteLink() {
  if (fd_ >= 0) ::close(fd_);
}

Expected<void> FdByteLink::Write(std::span<const std::uint8_t> bytes) {
  if (fd_ < 0) return tl::unexpected(LinkBrokenError(name_, device_, 0));
  using Clock = std::chrono::steady_clock;
  const Clock::time_point deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(write_deadline_);
  std::size_t done = 0;
  while (done < bytes.size()) {
    // A socket whose peer closed fails with EPIPE instead of raising SIGPIPE.
    const ssize_t n = is_socket_
                          ? ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL)
                          : ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n >= 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (errno == EINTR) continue;
    if (errno == EIO || errno == ENXIO || errno == EPIPE || errno == ENODEV)
      return tl::unexpected(LinkBrokenError(name_, device_, errno));
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      return MakeError(ErrorCode::kIo, "{}: write failed: {}", name_, std::strerror(errno));
    }
    // The device's buffer is full: wait for room, but never past the deadline (a wedged
    // adapter must not stall the control loop, which then stops the robot).
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) {
      return MakeError(
          ErrorCode::kTimeout,
          "{}: write did not complete within {} ms ({} of {} bytes sent): the link "
          "is not draining",
          name_, std::chrono::duration_cast<std::chrono::milliseconds>(write_deadline_).count(),
          done, bytes.size());
    }
    pollfd p{fd_, POLLOUT, 0};
    if (::poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000))) < 0 && errno != EINTR) {
      return MakeError(ErrorCode::kIo, "{}: poll failed: {}", name_, std::strerror(errno));
    }
  }
  return {};
}

Expected<std::size_t> FdByteLink::Read(std::span<std::uint8_t> buffer, Duration timeout) {
  if (fd_ < 0) return Gone(0);
  pollfd p{fd_, POLLIN, 0};
  const int ms =
      static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count());
  const int ready = ::poll(&p, 1, std::max(0, ms));
  if (ready < 0) {
    if (errno == EINTR) return std::size_t{0};
    return MakeError(ErrorCode::kIo, "{}: poll failed: {}", name_, std::strerror(errno));
  }
  if (ready == 0) return std::size_t{0};
  if (p.revents & POLLNVAL) return MakeError(ErrorCode::kInternal, "{}: link closed", name_);
  const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
  if (n < 0) {
    if (errno == EAGAIN || errno == EINTR) return std::size_t{0};
    return Gone(errno);  // EIO, ENXIO: a tty whose adapter or other end went away
  }
  if (n == 0 && (p.revents & (POLLHUP | POLLERR))) return Gone(0);
  return static_cast<std::size_t>(n);
}

namespace {
Expected<speed_t> BaudConstant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    default:
      return MakeError(ErrorCode::kInvalidArgument, "unsupported baud rate {}", baud);
  }
}
}  // namespace

namespace {
// The descriptor of `device` opened raw at `baud` (see OpenSerialPort).
Expected<int> OpenSerialFd(const std::string& device, int baud) {
  auto speed = BaudConstant(baud);
  if (!speed) return tl::unexpected(speed.error());
  std::error_code ec;
  if (!std::filesystem::exists(device, ec)) return tl::unexpected(SerialOpenError(device, ENOENT));
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) return tl::unexpected(SerialOpenError(device, errno));
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    const int err = errno;
    ::close(fd);
    return MakeError(ErrorCode::kIo,
                     "{}: not a serial device ({}): give the robot's serial port, e.g. "
                     "/dev/ttyUSB0",
                     device, std::strerror(err));
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  ::cfsetispeed(&tio, *speed);
  ::cfsetospeed(&tio, *speed);
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
    const int err = errno;
    ::close(fd);
    return MakeError(ErrorCode::kIo, "{}: cannot configure: {}", device, std::strerror(err));
  }
  ::tcflush(fd, TCIOFLUSH);
  return fd;
}
}  // namespace

Expected<std::unique_ptr<FdByteLink>> OpenSerialPort(const std::string& device, int baud) {
  auto fd = OpenSerialFd(device, baud);
  if (!fd) return tl::unexpected(fd.error());
  return std::make_unique<FdByteLink>(*fd, device, device, baud);
}

Expected<void> FdByteLink::Reopen() {
  if (baud_ <= 0 || device_.empty())
    return MakeError(ErrorCode::kUnsupported, "{}: not a serial port; cannot reopen it", name_);
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  auto fd = OpenSerialFd(device_, baud_);
  if (!fd) return tl::unexpected(fd.error());
  fd_ = *fd;
  return {};
}

Expected<std::pair<std::unique_ptr<FdByteLink>, std::unique_ptr<FdByteLink>>> MakeLinkPair() {
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK, 0, fds) != 0) {
    return MakeError(ErrorCode::kIo, "socketpair failed: {}", std::strerror(errno));
  }
  return std::make_pair(std::make_unique<FdByteLink>(fds[0], "link-a"),
                        std::make_unique<FdByteLink>(fds[1], "link-b"));
}

Expected<PseudoTerminal> OpenPseudoTerminal() {
  const int fd = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) return MakeError(ErrorCode::kIo, "posix_openpt failed: {}", std::strerror(errno));
  auto master = std::make_unique<FdByteLink>(fd, "pty-master");
  if (::grantpt(fd) != 0 || ::unlockpt(fd) != 0) {
    return MakeError(ErrorCode::kIo, "cannot unlock pseudo-terminal: {}", std::strerror(errno));
  }
  const char* name = ::ptsname(fd);
  if (!name) return MakeError(ErrorCode::kIo, "ptsname failed");
  termios tio{};
  ::tcgetattr(fd, &tio);
  ::cfmakeraw(&tio);
  ::tcsetattr(fd, TCSANOW, &tio);
  return PseudoTerminal{std::move(master), name};
}

}  // namespace floornav::robot
