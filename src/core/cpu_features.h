// Run-time CPU feature detection for the SIMD backends.
#pragma once

namespace landsight {

bool cpu_has_sse41();
bool cpu_has_avx2();
// AVX-512 F, BW, VL and VNNI, with the OS saving the 512-bit state (what segment/avx512 uses).
bool cpu_has_avx512();
bool cpu_has_neon();

}  // namespace landsight
