// What the C API's translation units share: the status a failure carries, the guard that turns
// every exception into a status and a message, the frame checks and the backend choice.
#pragma once

#include <exception>
#include <new>
#include <string>
#include <string_view>
#include <utility>

#include "landsight/backend.h"
#include "landsight/error.h"
#include "landsight/image.h"
#include "landsight/landsight.h"

namespace landsight::capi {

// A failure whose status is known; thrown inside the API only, never across it.
struct Failure {
  ls_status status;
  std::string message;
};

[[noreturn]] inline void fail(ls_status status, std::string message) {
  throw Failure{status, std::move(message)};
}

// Runs `body`, rethrowing a landsight::Error from the library as a Failure of `status` (the
// calling context knows what kind of problem the library found: a bad preset, model, frame).
template <typename Body>
decltype(auto) with_status(ls_status status, Body&& body) {
  try {
    return std::forward<Body>(body)();
  } catch (const Error& e) {
    fail(status, e.what());
  }
}

// Records the outcome of a call: `message` ("" on success) into the thread's last error and,
// when given, the handle's. Never throws (a message that cannot be stored is cut to nothing).
void record(std::string* handle_error, const char* message) noexcept;
// The thread's last message (a thread-local buffer).
const char* thread_message_text() noexcept;

// Runs `body` and returns LS_OK, or the status of what it threw, with "function: message" in
// the thread's and the handle's last error. No exception leaves it.
template <typename Body>
ls_status guarded(std::string* handle_error, const char* function, Body&& body) noexcept {
  ls_status status = LS_INTERNAL;
  const char* text = nullptr;
  std::string message;
  try {
    std::forward<Body>(body)();
    record(handle_error, "");
    return LS_OK;
  } catch (const Failure& f) {
    status = f.status;
    text = f.message.c_str();
    try {
      message = std::string(function) + ": " + f.message;
      text = message.c_str();
    } catch (...) {
    }
    record(handle_error, text);
    return status;
  } catch (const std::bad_alloc&) {
    record(handle_error, "out of memory");
    return LS_OUT_OF_MEMORY;
  } catch (const std::exception& e) {
    // A landsight::Error no context classified, or a standard library failure: a bug here.
    try {
      message = std::string(function) + ": internal error: " + e.what();
      text = message.c_str();
    } catch (...) {
      text = "internal error";
    }
    record(handle_error, text);
    return LS_INTERNAL;
  } catch (...) {
    record(handle_error, "internal error: unknown exception");
    return LS_INTERNAL;
  }
}

// Throws Failure(LS_INVALID_ARGUMENT) naming `what` when `pointer` is NULL.
inline void require_pointer(const void* pointer, const char* what) {
  if (pointer == nullptr) fail(LS_INVALID_ARGUMENT, std::string(what) + " is NULL");
}

// "nan", "inf", or the number as %g.
std::string number_text(double value);

// Checks a frame's fields (pointers, sizes, stride, format); returns its bytes per pixel.
// LS_INVALID_ARGUMENT for NULL data, sizes out of 1..65535, stride < width * bytes per pixel,
// an unknown format; LS_BAD_FRAME for an odd UYVY width.
int check_frame(const ls_frame* frame);

// The frame as a library view: channels 1 (grey) or 2 (UYVY, the bytes as they are).
ImageView frame_view(const ls_frame& frame);

// The backend of one stage for `name` (NULL = the library default), as the command's --backend:
// auto = the stage's fastest port here; a named backend where the stage has a port to it, the
// scalar reference where it has none. LS_INVALID_ARGUMENT for an unknown name,
// LS_BACKEND_UNAVAILABLE for a backend not compiled in or not usable here.
Backend stage_backend(std::string_view stage, const char* name);

}  // namespace landsight::capi
