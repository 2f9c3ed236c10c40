// The texton dictionary as kernels/texton.cl reads it, shared by texton/opencl and
// segment/opencl (whose program is built behind texton.cl and reuses texton_nearest()).
#pragma once

#include <string>
#include <vector>

#include "landsight/texton.h"
#include "opencl/opencl_runtime.h"

namespace landsight::opencl {

// The textons in the representation the scalar kernel (scalar/texton_kernel.h) chooses for this
// dictionary: int values when it proves int sums exact (`wide` false), else long values in
// fixed point with `fraction_bits`. Throws Error where the scalar kernel does (values too large
// for exact int64 sums).
struct TextonDeviceValues {
  bool wide = false;
  int fraction_bits = 0;
  std::vector<cl_int> values32;   // !wide: [texton][value]
  std::vector<cl_long> values64;  // wide: [texton][value], round(value * 2^fraction_bits)
};

TextonDeviceValues texton_device_values(const TextonDictionary& dictionary);

// The TEXTON_* build options of kernels/texton.cl for this dictionary.
std::string texton_build_options(const TextonDictionary& dictionary, const TextonDeviceValues& v);

// A read-only device copy of the values (int or long, as `v.wide` says).
cl::Buffer texton_value_buffer(const cl::Context& context, const TextonDeviceValues& v);

}  // namespace landsight::opencl
