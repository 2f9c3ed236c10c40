// landsight._landsight: the Python module. Every call converts its arguments, then runs the C++
// work with the GIL released.
#include <pybind11/pybind11.h>

#include "bindings.h"
#include "landsight/config.h"
#include "landsight/error.h"
#include "io/preset_file.h"

#ifndef LANDSIGHT_VERSION
#error "LANDSIGHT_VERSION must be defined (python/CMakeLists.txt)"
#endif

PYBIND11_MODULE(_landsight, m) {
  namespace py = pybind11;
  m.doc() = "landsight: the flow and appearance pipeline of a landing drone's downward camera";
  // landsight::Error carries the library's message (what was wrong, which value, what is allowed).
  py::register_exception<landsight::Error>(m, "Error", PyExc_RuntimeError);
  m.attr("__version__") = LANDSIGHT_VERSION;
  m.def("preset_names", &landsight::io::preset_names, "Names of the built-in presets.");
  landsight::python::register_stages(m);
  landsight::python::register_flow(m);
  landsight::python::register_model(m);
}
