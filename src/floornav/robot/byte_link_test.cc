#include "floornav/robot/byte_link.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <chrono>
#include <vector>

namespace floornav::robot {
namespace {

using ::testing::HasSubstr;

TEST(ByteLinkTest, AWedgedWriterReturnsATimeoutWithinTheDeadline) {
  auto pair = MakeLinkPair();
  ASSERT_TRUE(pair) << pair.error().message;
  auto& [writer, reader] = *pair;
  writer->SetWriteDeadline(std::chrono::milliseconds(150));
  // The reader never reads: once the socket buffers are full the writer is wedged.
  const std::vector<std::uint8_t> chunk(64 * 1024, 0x55);
  const auto start = std::chrono::steady_clock::now();
  Expected<void> written;
  for (int i = 0; i < 200 && written; ++i) written = writer->Write(chunk);
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_FALSE(written) << "200 x 64 KiB were accepted by a peer that never reads";
  EXPECT_EQ(written.error().code, ErrorCode::kTimeout);
  EXPECT_THAT(written.error().message, HasSubstr("within 150 ms"));
  // The failing write waited at most its deadline (plus scheduling slack); the earlier ones
  // returned at once while the buffers still had room.
  EXPECT_LT(elapsed_s, 0.15 + 0.5);
  const auto again = std::chrono::steady_clock::now();
  EXPECT_FALSE(writer->Write(chunk));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - again).count(),
            0.15 + 0.5);
}

TEST(ByteLinkTest, ASerialPortNobodyReadsTimesOutWithinItsDeadline) {
  auto pty = OpenPseudoTerminal();
  ASSERT_TRUE(pty) << pty.error().message;
  auto port = OpenSerialPort(pty->slave_path, 9600);
  ASSERT_TRUE(port) << port.error().message;
  (*port)->SetWriteDeadline(std::chrono::milliseconds(30));
  // The master end never reads: the terminal's buffer fills, then the port is wedged.
  const std::vector<std::uint8_t> chunk(4096, 0x55);
  Expected<void> written;
  int writes = 0;
  for (; writes < 1000 && written; ++writes) written = (*port)->Write(chunk);
  ASSERT_FALSE(written) << "4 MB were accepted by a terminal nobody reads";
  EXPECT_EQ(written.error().code, ErrorCode::kTimeout);
  EXPECT_THAT(written.error().message, HasSubstr("within 30 ms"));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE((*port)->Write(chunk));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
            0.03 + 0.5);
}

TEST(ByteLinkTest, ASerialPortReopensItsDeviceAndASocketCannot) {
  auto pty = OpenPseudoTerminal();
  ASSERT_TRUE(pty) << pty.error().message;
  auto port = OpenSerialPort(pty->slave_path, 9600);
  ASSERT_TRUE(port) << port.error().message;
  ASSERT_TRUE((*port)->Reopen());
  const std::vector<std::uint8_t> packet = {0xFA, 0xFB, 0x03, 0x00, 0x00, 0x00};
  ASSERT_TRUE((*port)->Write(packet));
  std::vector<std::uint8_t> got(16);
  auto n = pty->master->Read(got, std::chrono::milliseconds(200));
  ASSERT_TRUE(n);
  EXPECT_EQ(*n, packet.size());
  // The device goes away: reopening fails as a missing device, and the closed link says so.
  pty->master.reset();
  auto again = (*port)->Reopen();
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().code, ErrorCode::kNotFound);
  EXPECT_FALSE((*port)->Write(packet));
  EXPECT_FALSE((*port)->Read(got, std::chrono::milliseconds(0)));

  auto pair = MakeLinkPair();
  ASSERT_TRUE(pair);
  auto socket = pair->first->Reopen();
  ASSERT_FALSE(socket);
  EXPECT_EQ(socket.error().code, ErrorCode::kUnsupported);
}

TEST(ByteLinkTest, AWriteThePeerDrainsCompletes) {
  auto pair = MakeLinkPair();
  ASSERT_TRUE(pair) << pair.error().message;
  auto& [writer, reader] = *pair;
  const std::vector<std::uint8_t> packet = {0xFA, 0xFB, 0x03, 0x00, 0x00, 0x00};
  ASSERT_TRUE(writer->Write(packet));
  std::vector<std::uint8_t> got(16);
  auto n = reader->Read(got, std::chrono::milliseconds(100));
  ASSERT_TRUE(n);
  EXPECT_EQ(*n, packet.size());
}

TEST(ByteLinkTest, OpenFailuresSayWhatToCheck) {
  EXPECT_THAT(SerialOpenError("/dev/ttyUSB0", EACCES).message, HasSubstr("dialout"));
  EXPECT_THAT(SerialOpenError("/dev/ttyUSB0", EBUSY).message, HasSubstr("another program"));
  const Error missing = SerialOpenError("/dev/ttyUSB0", ENOENT);
  EXPECT_EQ(missing.code, ErrorCode::kNotFound);
  EXPECT_THAT(missing.message, HasSubstr("plugged in"));
  auto port = OpenSerialPort("/dev/floornav-no-such-tty", 9600);
  ASSERT_FALSE(port);
  EXPECT_THAT(port.error().message, HasSubstr("plugged in"));
}

TEST(ByteLinkTest, APeerThatWentAwayIsNamedAsSuch) {
  auto pair = MakeLinkPair();
  ASSERT_TRUE(pair);
  pair->second.reset();
  std::vector<std::uint8_t> got(16);
  auto n = pair->first->Read(got, std::chrono::milliseconds(100));
  ASSERT_FALSE(n);
  EXPECT_THAT(n.error().message, HasSubstr("the other end closed the link"));
}

TEST(ByteLinkTest, APseudoTerminalWhoseMasterClosedIsAClosedLink) {
  auto pty = OpenPseudoTerminal();
  ASSERT_TRUE(pty) << pty.error().message;
  auto port = OpenSerialPort(pty->slave_path, 9600);
  ASSERT_TRUE(port) << port.error().message;
  pty->master.reset();
  std::vector<std::uint8_t> got(16);
  auto n = (*port)->Read(got, std::chrono::milliseconds(200));
  ASSERT_FALSE(n);
  // The slave node goes with its master: to the driver it is a device that vanished.
  EXPECT_THAT(n.error().message, ::testing::AnyOf(HasSubstr("the other end closed the link"),
                                                  HasSubstr("the device vanished")));
}

TEST(ByteLinkTest, ADeviceNodeThatDisappearedIsAVanishedDevice) {
  EXPECT_THAT(LinkBrokenError("/dev/ttyUSB7", "/dev/floornav-gone", EIO).message,
              HasSubstr("the device vanished"));
  EXPECT_THAT(LinkBrokenError("/dev/null", "/dev/null", EIO).message,
              HasSubstr("the other end closed"));
}

}  // namespace
}  // namespace floornav::robot
