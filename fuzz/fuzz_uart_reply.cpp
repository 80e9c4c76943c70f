// libFuzzer entry point for the SPIDAR-G6 UART reply reader (uart::ReplyReader) and the
// BOARD_INFO decoder.
// The body, and the contract it checks, is oph::fuzz::check_uart_reply (fuzz/fuzz_checks.hpp).
#include "fuzz/fuzz_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return oph::fuzz::fuzz_one("uart_reply", oph::fuzz::check_uart_reply, data, size);
}
