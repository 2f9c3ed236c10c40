// Atomic file output for the I/O layer: the core's writer (core/atomic_write.h), which writes
// a temporary file next to the destination, fsyncs it and renames it over the destination only
// once complete, so a failure never leaves a half-written output behind.
#pragma once

#include "core/atomic_write.h"

namespace landsight::io {

using landsight::temporary_path_for;
using landsight::temporary_prefix_for;
using landsight::write_file_atomic;

}  // namespace landsight::io
