// Paparazzi SSL text files (learn/paparazzi_format.h): import_paparazzi_text. Input layout:
// byte 0 picks the texton count (1..4), byte 1 the patch size (1..4), the rest is the
// dictionary text, then '|' (never part of a number), then the linear map text. An accepted
// model must be valid.
#include <cstdint>
#include <string_view>

#include "fuzz_support.h"
#include "learn/paparazzi_format.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace landsight;
  if (size < 2) return 0;
  PaparazziImportParams params;
  params.textons = 1 + data[0] % 4;
  params.patch_size = 1 + data[1] % 4;
  params.patches_per_image = 10;
  const std::string_view rest = fuzz::text_of(data + 2, size - 2);
  const std::size_t bar = rest.find('|');
  const std::string_view dictionary = rest.substr(0, bar);
  const std::string_view map = bar == std::string_view::npos ? std::string_view() : rest.substr(bar + 1);
  Model model;
  if (!fuzz::accepts([&] {
        model = import_paparazzi_text(dictionary, map, params, "Dictionary_fuzz.dat",
                                      "LinearMap_fuzz.dat");
      })) {
    return 0;
  }
  fuzz::check(fuzz::accepts([&] { model.validate(); }), "an imported model must validate");
  fuzz::check(model.dictionary.textons == params.textons &&
                  model.regression.weights.size() == static_cast<std::size_t>(params.textons),
              "imported sizes differ from the params");
  return 0;
}
