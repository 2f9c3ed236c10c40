// Shared pieces of the landsight Python module: numpy arrays as image views, backend arguments,
// and the registration function of each part of the module.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>  // in every file of the module: type casters must agree (ODR)
#include <pybind11/pybind11.h>

#include "io/preset_file.h"
#include "landsight/backend.h"
#include "landsight/image.h"

namespace landsight::python {

namespace py = pybind11;

// A numpy array as an ImageView. A C-contiguous array, or any array whose pixels are packed
// within a row (a slice of rows or of a column range), is viewed in place with its row stride;
// any other layout (a transposed array, a step along columns, negative strides) is copied into
// a packed array first. `array` keeps the pixels alive for as long as the view is used.
struct ImageArg {
  py::array array;
  ImageView view;
};

// `value` must be a numpy uint8 array: (H, W) when channels == 1, (H, W, channels) otherwise
// ((H, W, 1) is accepted for one channel). `what` names the argument in messages. TypeError for
// another type or dtype, ValueError for another shape.
ImageArg image_arg(const py::handle& value, const char* what, int channels = 1);

// The shape of an array as Python prints it, e.g. "(240, 320, 3)".
std::string shape_text(const py::array& array);

// The backend of `stage` for a `backend=` argument: None -> LANDSIGHT_BACKEND, else the build
// default (auto unless built otherwise); a string -> "auto" or a backend's name. auto resolves
// to the fastest port of the stage here.
Backend stage_backend(std::string_view stage, const py::handle& backend);

// A preset by name (e.g. "paper") or .toml path (str or os.PathLike), then `camera` (None or a
// dict of fx, fy, cx, cy in px) and `set` (None or a dict {"section.key": value}, what the CLI's
// --set section.key=value does), validated. landsight.Error for what the presets reject,
// TypeError/ValueError for arguments of the wrong kind.
io::Preset make_preset(const py::handle& preset, const py::handle& camera, const py::handle& set);

void register_stages(py::module_& m);  // backends(), corners(), track()
void register_flow(py::module_& m);    // Flow
void register_model(py::module_& m);   // Model

}  // namespace landsight::python
