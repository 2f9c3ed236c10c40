// Model files (landsight/model.h): deserialize_model on arbitrary bytes. The checksum would stop
// almost every mutation at the header, so each input is also tried with its size field and CRC
// made right, which lets the fuzzer reach the sections. An accepted model must describe itself
// and survive serialize -> deserialize -> serialize unchanged.
#include <cstdint>
#include <cstring>
#include <span>
#include <string>

#include "core/crc32.h"
#include "fuzz_support.h"
#include "landsight/model.h"

namespace {

using namespace landsight;

void try_model(std::string_view bytes) {
  Model model;
  if (!fuzz::accepts([&] { model = deserialize_model(bytes, "fuzz.lsm"); })) return;
  (void)describe_model(model);
  std::string first;
  fuzz::check(fuzz::accepts([&] { first = serialize_model(model); }),
              "an accepted model must serialize");
  Model again;
  fuzz::check(fuzz::accepts([&] { again = deserialize_model(first, "again"); }),
              "a serialized model must load");
  std::string second;
  fuzz::check(fuzz::accepts([&] { second = serialize_model(again); }),
              "a reloaded model must serialize");
  fuzz::check(first == second, "serialize -> deserialize -> serialize is not the identity");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes = fuzz::text_of(data, size);
  try_model(bytes);
  // Header (24 bytes) + checksum (4): fix the size field and the CRC.
  if (size >= 28) {
    std::string fixed(bytes);
    const std::uint64_t n = fixed.size();
    for (int i = 0; i < 8; ++i) fixed[16 + i] = static_cast<char>((n >> (8 * i)) & 0xFFu);
    const std::size_t body = fixed.size() - 4;
    const std::uint32_t crc =
        crc32(std::span(reinterpret_cast<const std::uint8_t*>(fixed.data()), body));
    for (int i = 0; i < 4; ++i) fixed[body + i] = static_cast<char>((crc >> (8 * i)) & 0xFFu);
    if (fixed != bytes) try_model(fixed);
  }
  return 0;
}
