// Run-time CPU feature detection for the SIMD backends.
#pragma once

namespace landsight {

bool cpu_has_sse41();
bool cpu_has_avx2();
bool cpu_has_neon();

}  // namespace landsight
