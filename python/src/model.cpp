// Model: an appearance model file (landsight/model.h) and judging a still image with it.
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>

#include "bindings.h"
#include "landsight/judge.h"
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
  py::dict predict(const py::handle& image, const py::handle& patches, const py::handle& grid,
                   std::uint64_t seed, const py::handle& threshold, const py::handle& height,
                   const py::handle& backend, const py::handle& preset, const py::handle& camera) const;

 private:
  Model model_;
};

std::string type_name(const py::handle& value) {
  return py::str(py::type::of(value).attr("__name__"));
}

// An int argument (not a bool, whose int value would pass silently).
long long int_arg(const py::handle& value, const std::string& what) {
  if (py::isinstance<py::bool_>(value) || !py::isinstance<py::int_>(value)) {
    throw py::type_error(what + " must be an int, got " + type_name(value));
  }
  return value.cast<long long>();
}

std::optional<double> real_or_none(const py::handle& value, const char* what) {
  if (value.is_none()) return std::nullopt;
  if (py::isinstance<py::bool_>(value) || !(py::isinstance<py::float_>(value) || py::isinstance<py::int_>(value) ||
                                            py::hasattr(value, "__float__"))) {
    throw py::type_error(std::string(what) + " must be None or a number, got " + type_name(value));
  }
  const double v = value.cast<double>();
  if (!std::isfinite(v)) throw py::value_error(std::string(what) + " must be finite");
  return v;
}

// grid: None, "RxC" (e.g. "3x3") or (rows, cols).
std::pair<int, int> grid_arg(const py::handle& grid) {
  if (grid.is_none()) return {0, 0};
  const char* expected = "grid must be None, (rows, cols) or 'ROWSxCOLS' such as '3x3'";
  long long rows = 0, cols = 0;
  if (py::isinstance<py::str>(grid)) {
    const std::string text = grid.cast<std::string>();
    const std::size_t x = text.find('x');
    std::size_t used_r = 0, used_c = 0;
    try {
      if (x == std::string::npos || x == 0 || x + 1 >= text.size()) throw std::invalid_argument("");
      rows = std::stoll(text.substr(0, x), &used_r);
      cols = std::stoll(text.substr(x + 1), &used_c);
    } catch (const std::exception&) {
      throw py::value_error(std::string(expected) + ", got '" + text + "'");
    }
    if (used_r != x || used_c != text.size() - x - 1) {
      throw py::value_error(std::string(expected) + ", got '" + text + "'");
    }
  } else if (py::isinstance<py::tuple>(grid) || py::isinstance<py::list>(grid)) {
    const auto seq = py::reinterpret_borrow<py::sequence>(grid);
    if (seq.size() != 2) throw py::value_error(std::string(expected) + ", got " + std::string(py::repr(grid)));
    rows = int_arg(seq[0], "grid rows");
    cols = int_arg(seq[1], "grid cols");
  } else {
    throw py::type_error(std::string(expected) + ", got " + type_name(grid));
  }
  if (rows < 1 || cols < 1 || rows > 1000 || cols > 1000) {
    throw py::value_error("grid " + std::to_string(rows) + "x" + std::to_string(cols) +
                          " is invalid: rows and cols must be in 1..1000");
  }
  return {static_cast<int>(rows), static_cast<int>(cols)};
}

py::object optional_bool(const std::optional<bool>& value) {
  return value ? py::object(py::bool_(*value)) : py::object(py::none());
}

py::dict PyModel::predict(const py::handle& image, const py::handle& patches, const py::handle& grid,
                          std::uint64_t seed, const py::handle& threshold, const py::handle& height,
                          const py::handle& backend, const py::handle& preset,
                          const py::handle& camera) const {
  const Model& model = model_;
  // The array layout the model's pixel format needs, named in the error.
  const std::string format(pixel_format_name(model.params.format));
  const std::string what = "image (the model judges " + format + " images)";
  const ImageArg img = image_arg(image, what.c_str(), model.dictionary.channels());

  JudgeParams params;
  if (py::isinstance<py::str>(patches)) {
    if (patches.cast<std::string>() != "all") {
      throw py::value_error("patches must be None (the model's way), a number >= 1 or 'all', got '" +
                            patches.cast<std::string>() + "'");
    }
    params.every_position = true;
  } else if (!patches.is_none()) {
    const long long k = int_arg(patches, "patches");
    if (k < 1 || k > 100000000) {
      throw py::value_error("patches = " + std::to_string(k) + " is invalid: a number of patches >= 1, or 'all'");
    }
    params.patches = static_cast<int>(k);
  }
  params.seed = seed;
  std::tie(params.grid_rows, params.grid_cols) = grid_arg(grid);
  params.threshold = real_or_none(threshold, "threshold");
  params.height_m = real_or_none(height, "height");
  if (params.height_m && !(*params.height_m > 0)) {
    throw py::value_error("height = " + std::to_string(*params.height_m) + " is invalid: must be > 0 m");
  }
  // The camera of `landsight predict`: the preset's (landsight unless named), with `camera` over it,
  // its ssl.ground_scale and its landing rule (ssl.grid_neighbour_weight).
  const io::Preset chosen = make_preset(preset, camera, py::none());
  params.camera = chosen.camera;
  params.ground_scale = chosen.ssl.ground_scale;
  params.neighbour_weight = chosen.ssl.grid_neighbour_weight;
  // Every position is labelled by the segment stage, K random ones by the texton stage.
  const bool every = params.every_position || (!params.patches && model.params.judge_every_position);
  params.backend = params.segment_backend = stage_backend(every ? "segment" : "texton", backend);

  FrameJudgement judged;
  {
    py::gil_scoped_release release;
    judged = judge_frame(model, img.view, params);
  }

  // The object `landsight predict --json` prints.
  const Judgement& whole = judged.whole;
  py::dict d;
  d["eps_hat"] = whole.eps_hat;
  d["entropy"] = whole.entropy;
  d["novelty"] = whole.novelty ? py::object(py::float_(*whole.novelty)) : py::object(py::none());
  d["classifier"] = model.naive_bayes.has_value();
  d["threshold"] = judged.threshold ? py::object(py::float_(*judged.threshold)) : py::object(py::none());
  d["obstacle"] = optional_bool(whole.obstacle);
  d["patches"] = whole.patches;
  d["ground_scale"] = judged.ground_scale;
  py::list histogram;
  for (float v : whole.histogram) histogram.append(static_cast<double>(v));
  d["histogram"] = histogram;
  if (judged.landing) {
    py::list cells;
    for (const CellJudgement& c : judged.cells) {
      py::dict cell;
      cell["row"] = c.row;
      cell["col"] = c.col;
      cell["eps_hat"] = c.judgement.eps_hat;
      cell["entropy"] = c.judgement.entropy;
      cell["novelty"] = c.judgement.novelty ? py::object(py::float_(*c.judgement.novelty)) : py::object(py::none());
      cell["obstacle"] = optional_bool(c.judgement.obstacle);
      cells.append(cell);
    }
    d["cells"] = cells;
    const GridChoice& choice = *judged.landing;
    py::dict landing;
    landing["row"] = choice.row;
    landing["col"] = choice.col;
    landing["index"] = choice.index;
    landing["eps_hat"] = choice.value;
    landing["risk"] = choice.risk;
    landing["safe"] = judged.threshold ? py::object(py::bool_(!choice.no_safe_cell)) : py::object(py::none());
    landing["offset_x_px"] = choice.offset_x_px;
    landing["offset_y_px"] = choice.offset_y_px;
    if (params.height_m) {
      landing["move_x_m"] = choice.move_x_m;
      landing["move_y_m"] = choice.move_y_m;
    }
    d["landing"] = landing;
  }
  return d;
}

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
                             "K: patches drawn per image at prediction (and, for a model that "
                             "judges every position, for the entropy and the novelty).")
      .def_property_readonly("judges_every_position", [](const PyModel& p) { return p.model().params.judge_every_position; },
                             "Whether predict labels every patch position by default (ssl.judge = "
                             "'every_position', the landsight preset's) rather than K random ones.")
      .def_property_readonly("classifier", [](const PyModel& p) { return p.model().naive_bayes.has_value(); },
                             "Whether the model has the Naive Bayes classifier.")
      .def_property_readonly("roughness_threshold", [](const PyModel& p) { return p.model().params.roughness_threshold; },
                             "eps* threshold (px per frame) of the classifier's training, or None.")
      .def_property_readonly("appearance_threshold", [](const PyModel& p) { return p.model().params.appearance_threshold; },
                             "Obstacle threshold on eps_hat chosen on the training samples (the one "
                             "judge applies by default), or None (older or imported models: judge "
                             "then applies roughness_threshold).")
      .def_property_readonly("reference_height_m", [](const PyModel& p) { return p.model().params.reference_height_m; },
                             "Median height (m) of the frames the model learnt from, or None (trained "
                             "without heights, older or imported): predict with a height resamples "
                             "the image by height / it first (the preset's ssl.ground_scale).")
      .def_property_readonly("regression_features",
                             [](const PyModel& p) { return std::string(regression_features_name(p.model().regression.features)); },
                             "What eps_hat is linear in: 'histogram' (the texton histogram, as the "
                             "paper, the presets' choice) or 'sqrt' (its square roots, ssl.features).")
      .def_property_readonly("regression_target",
                             [](const PyModel& p) { return std::string(regression_target_name(p.model().regression.target)); },
                             "What the regression learnt: 'linear' (eps* itself, as the paper) or "
                             "'log' (log(eps* + c), ssl.target; eps_hat is still in eps* units).")
      .def_property_readonly("source", [](const PyModel& p) { return py::bytes(p.model().params.source).attr("decode")("utf-8", "replace"); },
                             "Where the model came from (free text).")
      .def("predict", &PyModel::predict, py::arg("image"), py::arg("patches") = py::none(),
           py::arg("grid") = py::none(), py::arg("seed") = 1, py::arg("threshold") = py::none(),
           py::arg("height") = py::none(), py::arg("backend") = py::none(),
           py::arg("preset") = io::kDefaultPreset, py::arg("camera") = py::none(),
           "Judges a still image, as `landsight predict --json`: image is a uint8 array in the "
           "model's pixel format (grey (H, W), bgr or yuv (H, W, 3), uyvy (H, W, 2)); patches: "
           "None (the model's way: every position or its K), a number, or 'all' (every position: "
           "deterministic); grid: "
           "None, (rows, cols) or '3x3'; seed of the random patches (cell i: seed + 1 + i); "
           "threshold on eps_hat (None: the model's); height in m (adds the landing move); "
           "preset and camera give the focal lengths and principal point of the landing "
           "offsets. Returns a dict: eps_hat, entropy, classifier, threshold, obstacle, "
           "patches, histogram, and with a grid cells [{row, col, eps_hat, entropy, novelty, obstacle}] "
           "and landing {row, col, index, eps_hat, safe, offset_x_px, offset_y_px[, move_x_m, "
           "move_y_m]}.")
      .def("describe", [](const PyModel& p) { return describe_model(p.model()); },
           "What `landsight model info` prints.");
}

}  // namespace landsight::python
