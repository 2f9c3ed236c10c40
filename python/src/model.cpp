// Model: an appearance model file (landsight/model.h) and judging a still image with it.
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <optional>
#include <string>

#include "bindings.h"
#include "landsight/model.h"
#include "landsight/texton.h"

namespace landsight::python {
namespace {

class PyModel {
 public:
  explicit PyModel(Model model) : model_(std::move(model)) {}
  static PyModel load(const std::filesystem::path& path) {
    Model m;
    {
      py::gil_scoped_release release;
      m = load_model(path);
    }
    return PyModel(std::move(m));
  }
  void save(const std::filesystem::path& path) const {
    py::gil_scoped_release release;
    save_model(model_, path);
  }
  const Model& model() const { return model_; }

 private:
  Model model_;
};

}  // namespace

void register_model(py::module_& m) {
  py::class_<PyModel>(m, "Model", "An appearance model (texton dictionary, regression, optionally "
                                  "the Naive Bayes classifier), as `landsight train` writes it.")
      .def_static("load", &PyModel::load, py::arg("path"), "Reads a model file (.lsm).")
      .def("save", &PyModel::save, py::arg("path"), "Writes the model file atomically.")
      .def_property_readonly("format", [](const PyModel& p) { return std::string(pixel_format_name(p.model().params.format)); },
                             "Pixel format of the images it judges: grey, bgr, yuv or uyvy.")
      .def_property_readonly("channels", [](const PyModel& p) { return p.model().dictionary.channels(); })
      .def_property_readonly("textons", [](const PyModel& p) { return p.model().dictionary.textons; })
      .def_property_readonly("patch_size", [](const PyModel& p) { return p.model().dictionary.patch_size; })
      .def_property_readonly("patches_per_image", [](const PyModel& p) { return p.model().params.patches_per_image; },
                             "K: patches drawn per image at prediction.")
      .def_property_readonly("classifier", [](const PyModel& p) { return p.model().naive_bayes.has_value(); },
                             "Whether the model has the Naive Bayes classifier.")
      .def_property_readonly("roughness_threshold", [](const PyModel& p) { return p.model().params.roughness_threshold; },
                             "eps* threshold (px per frame) of the classifier's training, or None.")
      .def_property_readonly("source", [](const PyModel& p) { return py::bytes(p.model().params.source).attr("decode")("utf-8", "replace"); },
                             "Where the model came from (free text).")
      .def("describe", [](const PyModel& p) { return describe_model(p.model()); },
           "What `landsight model info` prints.");
}

}  // namespace landsight::python
