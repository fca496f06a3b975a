// What the Foxglove server reads from a client, without a socket: the frames (masking,
// lengths, fragmentation, control frames, the message size limit) and the client messages.
#include "floornav/foxglove/internal/ws_protocol.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace floornav::foxglove::ws {
namespace {

// A client frame: FIN, opcode, the mask bit with `key`, the payload length in its three forms.
std::string Frame(int opcode, const std::string& payload, bool fin = true,
                  std::string key = std::string("\x12\x34\x56\x78", 4), bool masked = true) {
  std::string f;
  f.push_back(static_cast<char>((fin ? 0x80 : 0) | opcode));
  const std::uint8_t mask_bit = masked ? 0x80 : 0;
  if (payload.size() < 126) {
    f.push_back(static_cast<char>(mask_bit | payload.size()));
  } else if (payload.size() < 65536) {
    f.push_back(static_cast<char>(mask_bit | 126));
    f.push_back(static_cast<char>(payload.size() >> 8));
    f.push_back(static_cast<char>(payload.size() & 0xFF));
  } else {
    f.push_back(static_cast<char>(mask_bit | 127));
    for (int i = 7; i >= 0; --i) f.push_back(static_cast<char>((payload.size() >> (8 * i)) & 0xFF));
  }
  if (!masked) return f + payload;
  f += key;
  for (std::size_t i = 0; i < payload.size(); ++i) f.push_back(payload[i] ^ key[i % 4]);
  return f;
}

TEST(FrameDecoder, UnmasksAndReassemblesFragmentsAroundAPing) {
  FrameDecoder decoder(1024);
  std::vector<FrameMessage> out;
  std::string error;
  const std::string stream = Frame(0x1, R"({"op":)", false) + Frame(0x9, "hi") +
                             Frame(0x0, R"("subscribe"})") + Frame(0x2, std::string("\x01\0", 2));
  // Byte by byte, as a slow socket hands them over.
  for (char c : stream) ASSERT_TRUE(decoder.Consume(std::string(1, c), out, &error)) << error;
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].kind, FrameMessage::kPing);
  EXPECT_EQ(out[0].payload, "hi");
  EXPECT_EQ(out[1].kind, FrameMessage::kText);
  EXPECT_EQ(out[1].payload, R"({"op":"subscribe"})");
  EXPECT_EQ(out[2].kind, FrameMessage::kBinary);
  EXPECT_EQ(out[2].payload, std::string("\x01\0", 2));
}

TEST(FrameDecoder, RefusesWhatAServerMustNotAccept) {
  std::string error;
  std::vector<FrameMessage> out;
  {  // A client frame without a mask.
    FrameDecoder decoder(1024);
    EXPECT_FALSE(decoder.Consume(Frame(0x1, "x", true, "", false), out, &error));
    EXPECT_TRUE(decoder.failed());
    EXPECT_FALSE(decoder.Consume(Frame(0x1, "x"), out, &error));  // the stream stays failed
  }
  {  // Text that is not UTF-8.
    FrameDecoder decoder(1024);
    EXPECT_FALSE(decoder.Consume(Frame(0x1, "\xff"), out, &error));
  }
  {  // A control frame with a payload over 125 bytes, and a fragmented one.
    FrameDecoder decoder(1024);
    EXPECT_FALSE(decoder.Consume(Frame(0x9, std::string(126, 'p')), out, &error));
    FrameDecoder fragmented(1024);
    EXPECT_FALSE(fragmented.Consume(Frame(0x9, "p", false), out, &error));
  }
  {  // A continuation with no message to continue.
    FrameDecoder decoder(1024);
    EXPECT_FALSE(decoder.Consume(Frame(0x0, "x"), out, &error));
  }
  EXPECT_TRUE(out.empty());
}

TEST(FrameDecoder, MessagesOverTheLimitAreRefusedBeforeTheirPayload) {
  std::string error;
  std::vector<FrameMessage> out;
  FrameDecoder decoder(1000);
  EXPECT_TRUE(decoder.Consume(Frame(0x2, std::string(1000, 'a')), out, &error)) << error;
  ASSERT_EQ(out.size(), 1u);
  // A header announcing 2^62 bytes: refused from the header alone, nothing allocated.
  std::string huge = Frame(0x2, "");
  huge[1] = static_cast<char>(0x80 | 127);
  huge.insert(2, std::string("\x40\0\0\0\0\0\0\0", 8));
  EXPECT_FALSE(decoder.Consume(huge, out, &error));
  // Fragments that reach the limit together.
  FrameDecoder fragments(1000);
  EXPECT_FALSE(fragments.Consume(
      Frame(0x2, std::string(600, 'a'), false) + Frame(0x0, std::string(600, 'b')), out, &error));
  EXPECT_EQ(out.size(), 1u);
}

TEST(FrameDecoder, ACloseFrameEndsTheStream) {
  std::string error;
  std::vector<FrameMessage> out;
  FrameDecoder decoder(1024);
  EXPECT_TRUE(decoder.Consume(Frame(0x8, std::string("\x03\xe8", 2) + "bye") + Frame(0x1, "x"), out,
                              &error));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].kind, FrameMessage::kClose);
  EXPECT_EQ(out[0].close_code, 1000);
  EXPECT_EQ(out[0].close_reason, "bye");
  FrameDecoder invalid(1024);
  EXPECT_FALSE(invalid.Consume(Frame(0x8, std::string("\x00\x01", 2)), out, &error));
}

const std::vector<WsChannel> kChannels = {{1, "/map", "json", "m", "{}", "jsonschema"},
                                          {2, "/odom", "json", "o", "{}", "jsonschema"}};
const std::vector<std::string> kTopics = {"/goal"};

TEST(DecodeClientText, SubscribesAndUnsubscribesKnownChannels) {
  ClientState client;
  auto d = DecodeClientText(
      R"({"op":"subscribe","subscriptions":[{"id":7,"channelId":1},{"id":8,"channelId":9}]})",
      kChannels, kTopics, client);
  ASSERT_EQ(d.subscribers.size(), 1u);
  EXPECT_EQ(d.subscribers[0], std::make_pair(1u, +1));
  ASSERT_EQ(d.statuses.size(), 1u);  // channel 9 is unknown
  EXPECT_EQ(d.statuses[0].level, kWarning);
  EXPECT_EQ(client.subscription_of_channel.at(1), 7u);
  // Subscribing again replaces the subscription id without counting a second subscriber.
  d = DecodeClientText(R"({"op":"subscribe","subscriptions":[{"id":9,"channelId":1}]})", kChannels,
                       kTopics, client);
  EXPECT_TRUE(d.subscribers.empty());
  d = DecodeClientText(R"({"op":"unsubscribe","subscriptionIds":[9, -1, "x"]})", kChannels, kTopics,
                       client);
  ASSERT_EQ(d.subscribers.size(), 1u);
  EXPECT_EQ(d.subscribers[0], std::make_pair(1u, -1));
  EXPECT_TRUE(client.subscription_of_channel.empty());
}

TEST(DecodeClientText, MalformedMessagesAreStatusesNeverExceptions) {
  ClientState client;
  for (const char* text : {"", "[]", "{", R"({"op":5})", R"({"op":"launch"})",
                           R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":-1}]})"}) {
    const auto d = DecodeClientText(text, kChannels, kTopics, client);
    EXPECT_EQ(d.statuses.size(), 1u) << text;
  }
  // An id beyond 32 bits is refused, not wrapped to channel 1.
  auto d =
      DecodeClientText(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":4294967297}]})",
                       kChannels, kTopics, client);
  EXPECT_TRUE(d.subscribers.empty());
  ASSERT_EQ(d.statuses.size(), 1u);
  EXPECT_EQ(d.statuses[0].level, kError);
  // encoding and schemaName that are not strings are read as "" (they used to throw).
  d = DecodeClientText(
      R"({"op":"advertise","channels":[{"id":3,"topic":"/goal","encoding":5,"schemaName":[]}]})",
      kChannels, kTopics, client);
  EXPECT_TRUE(d.statuses.empty());
  ASSERT_EQ(client.advertised.count(3), 1u);
  EXPECT_EQ(client.advertised.at(3).encoding, "");
}

TEST(DecodeClientBinary, PublishesOnlyOnAdvertisedChannels) {
  ClientState client;
  DecodeClientText(R"({"op":"advertise","channels":[{"id":3,"topic":"/goal","encoding":"json"},)"
                   R"({"id":4,"topic":"/cmd_vel"}]})",
                   kChannels, kTopics, client);
  EXPECT_EQ(client.advertised.size(), 1u);  // /cmd_vel is not a client topic
  auto d = DecodeClientBinary(std::string("\x01\x03\0\0\0{}", 7), client);
  ASSERT_TRUE(d.message);
  EXPECT_EQ(d.message->topic, "/goal");
  EXPECT_EQ(d.message->encoding, "json");
  EXPECT_EQ(d.message->payload, "{}");
  EXPECT_FALSE(DecodeClientBinary(std::string("\x01\x04\0\0\0{}", 7), client).message);
  EXPECT_FALSE(DecodeClientBinary(std::string("\x02\x03\0\0\0", 5), client).message);
  EXPECT_FALSE(DecodeClientBinary(std::string("\x01\x03\0\0", 4), client).message);
  DecodeClientText(R"({"op":"unadvertise","channelIds":[3]})", kChannels, kTopics, client);
  EXPECT_TRUE(client.advertised.empty());
}

}  // namespace
}  // namespace floornav::foxglove::ws
