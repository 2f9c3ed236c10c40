// numpy arrays as image views, and the backend argument.
#include <limits>
#include <string>

#include "bindings.h"

namespace landsight::python {

std::string shape_text(const py::array& array) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < array.ndim(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(array.shape(i));
  }
  if (array.ndim() == 1) s += ",";
  return s + ")";
}

ImageArg image_arg(const py::handle& value, const char* what, int channels) {
  if (!py::isinstance<py::array>(value)) {
    throw py::type_error(std::string(what) + " must be a numpy uint8 array, got " +
                         std::string(py::str(py::type::of(value).attr("__name__"))));
  }
  auto array = py::reinterpret_borrow<py::array>(value);
  if (!array.dtype().is(py::dtype::of<std::uint8_t>())) {
    throw py::type_error(std::string(what) + " must have dtype uint8, got " +
                         std::string(py::str(array.dtype())) +
                         " (convert it, e.g. with .astype(numpy.uint8), after scaling to 0..255)");
  }
  const bool one_channel_3d = channels == 1 && array.ndim() == 3 && array.shape(2) == 1;
  const bool shape_ok = channels == 1 ? (array.ndim() == 2 || one_channel_3d)
                                      : (array.ndim() == 3 && array.shape(2) == channels);
  if (!shape_ok) {
    const std::string expected =
        channels == 1 ? "a 2-D (height, width) array"
                      : "a 3-D (height, width, " + std::to_string(channels) + ") array";
    throw py::value_error(std::string(what) + " must be " + expected + ", got shape " +
                          shape_text(array));
  }
  const py::ssize_t h = array.shape(0), w = array.shape(1);
  constexpr py::ssize_t kMax = std::numeric_limits<int>::max() / 8;
  if (h < 1 || w < 1 || h > kMax || w > kMax || w * channels > kMax) {
    throw py::value_error(std::string(what) + " has shape " + shape_text(array) +
                          ": width and height must be at least 1");
  }
  // Pixels (and their channels) must be packed within a row; rows may be any positive distance
  // apart, which is what ImageView's stride is for.
  const py::ssize_t row_stride = h == 1 ? w * channels : array.strides(0);
  bool packed = array.strides(1) == channels || w == 1;
  if (array.ndim() == 3) packed = packed && (array.strides(2) == 1 || channels == 1);
  if (!packed || row_stride < w * channels) {
    array = py::array_t<std::uint8_t, py::array::c_style>::ensure(array);
    if (!array) throw py::value_error(std::string(what) + ": could not copy the array");
    return image_arg(array, what, channels);
  }
  ImageArg out;
  out.view.data = static_cast<const std::uint8_t*>(array.data());
  out.view.width = static_cast<int>(w);
  out.view.height = static_cast<int>(h);
  out.view.channels = channels;
  out.view.stride = row_stride;
  out.array = std::move(array);
  return out;
}

Backend stage_backend(std::string_view stage, const py::handle& backend) {
  if (backend.is_none()) return resolve_backend(default_backend_request(), stage);
  if (!py::isinstance<py::str>(backend)) {
    throw py::type_error("backend must be None or a name (auto, scalar, sse41, avx2, avx512, neon, opencl), got " +
                         std::string(py::str(py::type::of(backend).attr("__name__"))));
  }
  return resolve_backend(parse_backend_request(backend.cast<std::string>()), stage);
}

}  // namespace landsight::python
