// The C API's common part: status names, the thread's last error, frame checks, backends.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <type_traits>

#include "capi/capi_internal.h"

namespace landsight::capi {
namespace {

constexpr int kMaxSide = 65535;

// The thread's last message. A fixed buffer, so recording a failure never allocates (and so
// never fails) and a thread that never fails costs nothing.
constexpr std::size_t kThreadMessageSize = 1024;
thread_local char thread_message[kThreadMessageSize] = "";

void copy_message(char* out, std::size_t size, const char* message) {
  std::snprintf(out, size, "%s", message);
}

}  // namespace

const char* thread_message_text() noexcept { return thread_message; }

void record(std::string* handle_error, const char* message) noexcept {
  copy_message(thread_message, kThreadMessageSize, message);
  if (handle_error == nullptr) return;
  try {
    handle_error->assign(message);
  } catch (...) {
    handle_error->clear();
  }
}

std::string number_text(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", value);
  return buf;
}

int check_frame(const ls_frame* frame) {
  require_pointer(frame, "frame");
  require_pointer(frame->data, "frame->data");
  // A C caller may store any int in the enum field; reading it as ls_pixel_format would be
  // undefined in C++ for a value outside the enumerators, so its bytes are read as an integer.
  std::underlying_type_t<ls_pixel_format> format = 0;
  static_assert(sizeof format == sizeof frame->format);
  std::memcpy(&format, &frame->format, sizeof format);
  int bytes = 0;
  if (format == LS_PIXEL_GREY) {
    bytes = 1;
  } else if (format == LS_PIXEL_UYVY) {
    bytes = 2;
  } else {
    fail(LS_INVALID_ARGUMENT, "frame->format " + std::to_string(static_cast<long long>(format)) +
                                  " is unknown (LS_PIXEL_GREY = 0, LS_PIXEL_UYVY = 1)");
  }
  const char* name = bytes == 1 ? "grey" : "UYVY";
  if (frame->width < 1 || frame->width > kMaxSide || frame->height < 1 || frame->height > kMaxSide) {
    fail(LS_INVALID_ARGUMENT, std::string(name) + " frame size " + std::to_string(frame->width) + "x" +
                                  std::to_string(frame->height) + " is invalid: each side must be 1.." +
                                  std::to_string(kMaxSide) + " px");
  }
  const std::size_t row_bytes = static_cast<std::size_t>(frame->width) * static_cast<std::size_t>(bytes);
  if (frame->stride < row_bytes) {
    fail(LS_INVALID_ARGUMENT, std::string(name) + " frame stride " + std::to_string(frame->stride) +
                                  " bytes is less than a row of " + std::to_string(frame->width) +
                                  " px (" + std::to_string(row_bytes) + " bytes)");
  }
  if (frame->stride > static_cast<std::size_t>(PTRDIFF_MAX) / static_cast<std::size_t>(frame->height)) {
    fail(LS_INVALID_ARGUMENT, "frame stride " + std::to_string(frame->stride) + " bytes is too large");
  }
  if (bytes == 2 && frame->width % 2 != 0) {
    fail(LS_BAD_FRAME, "UYVY frame width " + std::to_string(frame->width) +
                           " is odd: a UYVY frame needs an even width (a chroma pair spans two pixels)");
  }
  return bytes;
}

ImageView frame_view(const ls_frame& frame) {
  return {frame.data, frame.width, frame.height, frame.format == LS_PIXEL_UYVY ? 2 : 1,
          static_cast<std::ptrdiff_t>(frame.stride)};
}

Backend stage_backend(std::string_view stage, const char* name) {
  const BackendRequest request = with_status(LS_INVALID_ARGUMENT, [&] {
    if (name == nullptr) return default_backend_request();
    return parse_backend_request(name);
  });
  if (request.is_auto()) return auto_backend(stage);
  const Backend wanted = *request.backend;
  const BackendStatus st = backend_status(wanted);
  if (!st.compiled || !st.available) {
    fail(LS_BACKEND_UNAVAILABLE, "backend '" + std::string(backend_name(wanted)) + "' is " +
                                     (st.compiled ? "not available here" : "not compiled into this library") +
                                     (st.detail.empty() ? std::string() : ": " + st.detail));
  }
  return stage_has_port(stage, wanted) ? wanted : Backend::scalar;
}

}  // namespace landsight::capi

extern "C" {

const char* ls_status_name(ls_status status) {
  switch (status) {
    case LS_OK: return "LS_OK";
    case LS_INVALID_ARGUMENT: return "LS_INVALID_ARGUMENT";
    case LS_IO_ERROR: return "LS_IO_ERROR";
    case LS_BAD_PRESET: return "LS_BAD_PRESET";
    case LS_BAD_MODEL: return "LS_BAD_MODEL";
    case LS_BAD_FRAME: return "LS_BAD_FRAME";
    case LS_BACKEND_UNAVAILABLE: return "LS_BACKEND_UNAVAILABLE";
    case LS_OUT_OF_MEMORY: return "LS_OUT_OF_MEMORY";
    case LS_INTERNAL: return "LS_INTERNAL";
  }
  return "LS_UNKNOWN_STATUS";
}

const char* ls_last_error(void) { return landsight::capi::thread_message_text(); }

}  // extern "C"
