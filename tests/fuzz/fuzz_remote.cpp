// libFuzzer harness of the render messages one MPI rank reads from another
// (engine/remote_render.hpp decoders): byte 0 picks the message (0 snapshot,
// 1 request, 2 output of remote_fuzz_sensor()), the rest is its bytes; what
// decodes is encoded again. Seeds: one of each (fuzz_corpus).
#include <cstddef>
#include <cstdint>
#include <span>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/remote_render.hpp"
#include "tests/fuzz/remote_fuzz_sensor.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace sensorcl;
  if (size == 0) return 0;
  const std::span<const uint8_t> message(data + 1, size - 1);
  try {
    if (data[0] == 0) (void)encode_snapshot(*decode_snapshot(message));
    else if (data[0] == 1) (void)decode_request(message);
    else (void)encode_output(decode_output(message, remote_fuzz_sensor()), remote_fuzz_sensor());
  } catch (const Error&) {
  }
  return 0;
}
