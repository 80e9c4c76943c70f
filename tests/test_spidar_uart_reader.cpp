// uart::ReplyReader, the UART driver's reply parser (split out of SpidarUart so it can be
// driven with bytes alone: here and in fuzz/fuzz_uart_reply.cpp), and the BOARD_INFO
// decoder of the enumeration probe. The driver's behaviour over a port is in
// test_spidar_uart.cpp.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include "haptics/devices/spidar/uart/spidar_uart.hpp"
#include "haptics/devices/spidar/uart/spidar_uart_reader.hpp"

namespace haptics = oph::haptics;
namespace uart = oph::haptics::uart;

namespace {

std::array<std::uint8_t, uart::ReplyReader::kReplyLength> reply(int board, const std::array<std::int16_t, 8>& pos) {
    std::array<std::uint8_t, uart::ReplyReader::kReplyLength> r{};
    r[0] = uart::header(uart::kCurrent, board);
    for (int m = 0; m < 8; ++m) uart::put_i16(&r[static_cast<std::size_t>(uart::kCurrentReplyPosOffset + 2 * m)], pos[static_cast<std::size_t>(m)]);
    return r;
}

}  // namespace

TEST(UartReplyReader, TakesRepliesInAnyChunksAndUnwraps) {
    uart::ReplyReader r(1024);
    EXPECT_EQ(r.add_board(2, 8), 0);
    EXPECT_EQ(r.add_board(5, 8), 1);
    EXPECT_EQ(r.channels(), 16);
    const auto a = reply(5, {100, -100, 0, 0, 0, 0, 0, 32767});
    for (std::uint8_t b : a) r.feed(std::span(&b, 1));  // one byte at a time
    EXPECT_TRUE(r.answered(1));
    EXPECT_FALSE(r.answered(0));
    EXPECT_EQ(r.count(8), 100);
    EXPECT_EQ(r.count(9), -100);
    EXPECT_EQ(r.count(15), 32767);
    r.clear_answered();
    r.feed(reply(5, {100, -100, 0, 0, 0, 0, 0, -32767}));  // +2 across the 16-bit wrap
    EXPECT_EQ(r.count(15), 32769);
    EXPECT_EQ(r.replies(), 2u);
    EXPECT_EQ(r.resyncs(), 0u);
    EXPECT_EQ(r.buffered(), 0u);
}

TEST(UartReplyReader, SkipsGarbageAndImplausibleRepliesAndDropsPartials) {
    uart::ReplyReader r(16);
    r.add_board(0, 8);
    r.feed(reply(0, {0, 0, 0, 0, 0, 0, 0, 0}));  // the first reply is taken as it is
    const std::array<std::uint8_t, 3> garbage{0x00, 0xFF, 0x31};  // 0x31: board 1, unknown
    r.feed(garbage);
    EXPECT_EQ(r.resyncs(), 1u);  // one run
    r.feed(reply(0, {17, 0, 0, 0, 0, 0, 0, 0}));  // 17 > 16 counts in one tick: a false header
    EXPECT_EQ(r.count(0), 0);
    EXPECT_EQ(r.buffered(), 0u);
    r.missed(0);  // a tick without its reply: 32 counts are plausible now
    r.feed(reply(0, {17, 0, 0, 0, 0, 0, 0, 0}));
    EXPECT_EQ(r.count(0), 17);
    const auto part = reply(0, {18, 0, 0, 0, 0, 0, 0, 0});
    r.feed(std::span(part).first(30));
    EXPECT_EQ(r.buffered(), 30u);
    const std::uint64_t before = r.resyncs();
    r.drop_partial();
    EXPECT_EQ(r.buffered(), 0u);
    EXPECT_EQ(r.resyncs(), before + 1);
    EXPECT_THROW(r.add_board(0, 8), std::invalid_argument);
    EXPECT_THROW(r.add_board(8, 8), std::invalid_argument);
    EXPECT_THROW(uart::ReplyReader(0), std::invalid_argument);
}

TEST(UartReplyReader, BoardInfoIsFoundAndDecodedAsTheProbeDoes) {
    const std::vector<std::uint8_t> in{0, 0, 0x0B, 7, 0, 8, 0, 4, 0, 0x0B};
    const std::uint8_t* r = haptics::find_board_info_reply(in, 3);
    ASSERT_EQ(r, in.data() + 2);
    EXPECT_EQ(haptics::find_board_info_reply(std::span(in).first(8), 3), nullptr);  // one field short
    const auto info = haptics::decode_board_info(std::span<const std::uint8_t, 7>(r, 7));
    ASSERT_TRUE(info);
    EXPECT_EQ(info->id, 3);
    EXPECT_TRUE(info->supported());
    const std::array<std::uint8_t, 7> no_model{0x08, 0, 0, 8, 0, 4, 0};
    EXPECT_FALSE(haptics::decode_board_info(no_model));
}

TEST(UartReplyReader, TheUnwrappedCountWrapsPastInt32InsteadOfOverflowing) {
    uart::ReplyReader r(32768);
    r.add_board(0, 1);
    std::uint16_t pos = 0;
    const int replies = 65540;  // 65540 x 32767 counts > 2^31
    for (int k = 0; k < replies; ++k) {
        pos = static_cast<std::uint16_t>(pos + 32767);
        r.feed(reply(0, {static_cast<std::int16_t>(pos), 0, 0, 0, 0, 0, 0, 0}));
    }
    EXPECT_EQ(r.replies(), static_cast<std::uint64_t>(replies));
    const std::int64_t moved = std::int64_t{replies} * 32767;
    EXPECT_EQ(r.count(0), static_cast<std::int32_t>(static_cast<std::uint32_t>(moved)));  // modulo 2^32
    EXPECT_LT(r.count(0), 0);
}
