// Flow: the flow pipeline (FAST -> selection -> LK -> de-rotation -> fit) over frames given one
// at a time, each call reporting what `landsight flow` writes for the pair it completes.
#include <atomic>
#include <cmath>
#include <iterator>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings.h"
#include "landsight/error.h"
#include "landsight/flow_geometry.h"
#include "landsight/flow_pipeline.h"

namespace landsight::python {
namespace {

std::string type_name(const py::handle& value) {
  return py::str(py::type::of(value).attr("__name__"));
}

// A real number argument (int or float, not bool).
double real_arg(const py::handle& value, const std::string& what) {
  if (py::isinstance<py::bool_>(value) ||
      !(py::isinstance<py::float_>(value) || py::isinstance<py::int_>(value) ||
        py::hasattr(value, "__float__"))) {
    throw py::type_error(what + " must be a number, got " + type_name(value));
  }
  return value.cast<double>();
}

// A sequence of `n` real numbers.
std::vector<double> reals_arg(const py::handle& value, std::size_t n, const std::string& what,
                              const char* meaning) {
  if (py::isinstance<py::str>(value) || !py::isinstance<py::sequence>(value)) {
    if (!py::isinstance<py::array>(value)) {
      throw py::type_error(what + " must be a sequence of " + std::to_string(n) + " numbers (" +
                           meaning + "), got " + type_name(value));
    }
  }
  const py::list items = py::list(py::reinterpret_borrow<py::object>(value));
  if (items.size() != n) {
    throw py::value_error(what + " must have " + std::to_string(n) + " numbers (" + meaning +
                          "), got " + std::to_string(items.size()));
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back(real_arg(items[i], what + "[" + std::to_string(i) + "]"));
    if (!std::isfinite(out.back())) throw py::value_error(what + " must be finite");
  }
  return out;
}

class Flow {
 public:
  Flow(const py::handle& preset, const py::handle& backend, const py::handle& fps,
       const py::handle& camera, const py::handle& set, std::uint64_t seed)
      : preset_(make_preset(preset, camera, set)) {
    if (!fps.is_none()) {
      preset_.fps = real_arg(fps, "fps");
      preset_.validate();
    }
    config_ = io::flow_config(preset_);
    config_.seed = seed;
    const char* stages[] = {"fast", "lk", "fit"};
    Backend* targets[] = {&config_.fast_backend, &config_.lk_backend, &config_.fit_backend};
    if (py::isinstance<py::dict>(backend)) {
      // Per stage: {"fast": "avx2", "lk": "opencl"}; a stage not named gets the default.
      const auto d = py::reinterpret_borrow<py::dict>(backend);
      for (const auto& [key, value] : d) {
        const std::string k = py::str(key);
        if (k != "fast" && k != "lk" && k != "fit") {
          throw py::value_error("backend: unknown stage '" + k + "' (the flow stages: fast, lk, fit)");
        }
      }
      for (int i = 0; i < 3; ++i) {
        *targets[i] = stage_backend(stages[i], d.contains(stages[i]) ? d[stages[i]] : py::none());
      }
    } else {
      for (int i = 0; i < 3; ++i) *targets[i] = stage_backend(stages[i], backend);
    }
  }

  py::object process(const py::handle& frame, const py::handle& gyro, const py::handle& height,
                     const py::handle& velocity, const py::handle& dt_arg) {
    const ImageArg img = image_arg(frame, "frame");
    const Shape shape = img.view.shape();
    if (frames_ > 0 && !(shape == shape_)) {
      throw py::value_error("frame has shape (" + std::to_string(shape.height) + ", " +
                            std::to_string(shape.width) + "), the frames before it (" +
                            std::to_string(shape_.height) + ", " + std::to_string(shape_.width) +
                            "); reset() starts a new sequence");
    }
    double dt = 1.0 / preset_.fps;
    if (!dt_arg.is_none()) {
      dt = real_arg(dt_arg, "dt");
      if (!(std::isfinite(dt) && dt > 0)) {
        throw py::value_error("dt = " + std::to_string(dt) + " is invalid: the seconds since the "
                              "previous frame, must be > 0");
      }
    }
    std::optional<GyroRates> rates;
    if (!gyro.is_none()) {
      const auto g = reals_arg(gyro, 3, "gyro", "wx, wy, wz in rad/s about the camera axes");
      rates = GyroRates{g[0], g[1], g[2]};
    }
    if (height.is_none() != velocity.is_none()) {
      throw py::value_error("height and velocity go together: the roughness threshold (paper "
                            "eq. 8) needs both");
    }
    std::optional<double> h;
    std::vector<double> v;
    if (!height.is_none()) {
      h = real_arg(height, "height");
      v = reals_arg(velocity, 3, "velocity", "vx, vy, vz in m/s, world frame, z up");
    }
    // Before anything changes: a bad height is an error, not a frame taken.
    std::optional<double> threshold;
    if (h) {
      threshold = roughness_threshold(std::hypot(v[0], v[1]), *h, preset_.camera.fx, 1.0 / dt,
                                      preset_.threshold);
    }
    // The pipeline and its buffers are used with the GIL released: one call at a time.
    if (busy_.exchange(true)) {
      throw std::runtime_error("Flow.process() is already running on this object in another thread; "
                            "use one Flow per thread");
    }
    struct Done {
      std::atomic<bool>& flag;
      ~Done() { flag = false; }
    } done{busy_};
    if (frames_ == 0) {
      shape_ = shape;
      py::gil_scoped_release release;
      pipeline_.configure(shape_, config_);
    }
    // The previous frame is kept as a copy: the caller may reuse its array for the next frame.
    std::vector<std::uint8_t>& next = frames_ % 2 == 0 ? buffers_[0] : buffers_[1];
    const std::vector<std::uint8_t>& prev = frames_ % 2 == 0 ? buffers_[1] : buffers_[0];
    const auto w = static_cast<std::size_t>(shape.width);
    next.resize(w * static_cast<std::size_t>(shape.height));
    for (int y = 0; y < shape.height; ++y) std::memcpy(next.data() + w * y, img.view.row(y), w);
    ++frames_;
    if (frames_ == 1) return py::none();

    const GreyView prev_view{prev.data(), shape.width, shape.height, 1, shape.width};
    const GreyView next_view{next.data(), shape.width, shape.height, 1, shape.width};
    const std::uint64_t index = frames_ - 2;  // the pair's first frame
    FlowRow row;
    {
      py::gil_scoped_release release;
      row = flow_row(pipeline_.process(prev_view, next_view, dt, rates, index));
    }
    // Keys from the library's list of the CLI's columns, in its order.
    const py::object values[] = {py::int_(index),         py::int_(row.corners),   py::int_(row.tracked),
                                 py::int_(row.inliers_u), py::int_(row.inliers_v), py::float_(row.eps_u),
                                 py::float_(row.eps_v),   py::float_(row.eps),     py::float_(row.div),
                                 py::bool_(row.valid)};
    static_assert(std::size(values) == kFlowColumns.size());
    py::dict d;
    for (std::size_t c = 0; c < kFlowColumns.size(); ++c) d[py::str(std::string(kFlowColumns[c]))] = values[c];
    if (threshold) {
      d["threshold"] = *threshold;
      d["obstacle"] = row.valid ? py::object(py::bool_(row.eps > *threshold)) : py::object(py::none());
    }
    return d;
  }

  void reset() { frames_ = 0; }
  std::uint64_t frames() const { return frames_; }
  double fps() const { return preset_.fps; }
  std::string preset_name() const { return preset_.name; }
  py::dict backends() const {
    py::dict d;
    d["fast"] = std::string(backend_name(config_.fast_backend));
    d["lk"] = std::string(backend_name(config_.lk_backend));
    d["fit"] = std::string(backend_name(config_.fit_backend));
    return d;
  }
  bool device_resident() const { return frames_ > 0 && pipeline_.device_resident(); }

 private:
  io::Preset preset_;
  FlowConfig config_;
  FlowPipeline pipeline_;
  Shape shape_{};
  std::atomic<bool> busy_{false};
  std::uint64_t frames_ = 0;             // frames given since construction or reset()
  std::vector<std::uint8_t> buffers_[2];  // frame i is in buffers_[i % 2]
};

}  // namespace

io::Preset make_preset(const py::handle& preset, const py::handle& camera, const py::handle& set) {
  if (!(py::isinstance<py::str>(preset) || py::hasattr(preset, "__fspath__"))) {
    throw py::type_error("preset must be a preset's name (e.g. 'paper') or a .toml path, got " +
                         type_name(preset));
  }
  const std::string name = py::str(py::module_::import("os").attr("fspath")(preset));
  io::Preset p = io::load_preset(name);
  if (!camera.is_none()) {
    if (!py::isinstance<py::dict>(camera)) {
      throw py::type_error("camera must be None or a dict with fx, fy, cx, cy (px), got " + type_name(camera));
    }
    for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(camera)) {
      const std::string k = py::str(key);
      double* field = k == "fx" ? &p.camera.fx : k == "fy" ? &p.camera.fy : k == "cx" ? &p.camera.cx
                    : k == "cy" ? &p.camera.cy : nullptr;
      if (field == nullptr) {
        throw py::value_error("camera: unknown key '" + k + "' (valid: fx, fy, cx, cy; px, negative cx/cy = image centre)");
      }
      *field = real_arg(value, "camera['" + k + "']");
    }
  }
  if (!set.is_none()) {
    if (!py::isinstance<py::dict>(set)) {
      throw py::type_error("set must be None or a dict {'section.key': value}, e.g. {'fast.threshold': 30}, got " +
                           type_name(set));
    }
    for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(set)) {
      if (!py::isinstance<py::str>(key)) throw py::type_error("set: keys must be 'section.key' strings");
      // The CLI's --set section.key=value: the text of the value, as the presets parse it.
      io::apply_override(p, std::string(py::str(key)) + "=" + std::string(py::str(value)));
    }
  }
  p.validate();
  return p;
}

void register_flow(py::module_& m) {
  py::class_<Flow>(m, "Flow",
                   "The flow pipeline (FAST -> selection -> LK -> de-rotation -> fit) over a "
                   "sequence of grey frames given one at a time, as `landsight flow`.")
      .def(py::init<const py::handle&, const py::handle&, const py::handle&, const py::handle&,
                    const py::handle&, std::uint64_t>(),
           py::arg("preset") = io::kDefaultPreset, py::arg("backend") = py::none(), py::arg("fps") = py::none(),
           py::arg("camera") = py::none(), py::arg("set") = py::none(), py::arg("seed") = 1,
           "preset: a built-in preset's name or a .toml file; backend: None (LANDSIGHT_BACKEND, "
           "else auto), a name for every stage, or a dict per stage {'fast': ..., 'lk': ..., "
           "'fit': ...}; fps: frames/s, the frame interval when process() gets no dt (None: "
           "the preset's camera.fps); camera: {'fx', 'fy', 'cx', 'cy'} in px over the preset's; "
           "set: {'section.key': value} overrides as the CLI's --set; seed: RANSAC seed (the "
           "pair starting at frame i uses seed + i).")
      .def("process", &Flow::process, py::arg("frame"), py::arg("gyro") = py::none(),
           py::arg("height") = py::none(), py::arg("velocity") = py::none(), py::arg("dt") = py::none(),
           "Adds a frame (2-D uint8, the shape of the first). The first frame returns None; each "
           "later one returns the dict of `landsight flow`'s columns for the pair it completes: "
           "frame (index of the pair's first frame, from 0), corners, tracked, inliers_u, "
           "inliers_v, eps_u, eps_v, eps (px per frame), div (V_z/h in 1/s), valid. gyro: (wx, "
           "wy, wz) rad/s about the camera axes over the interval, for de-rotation; dt: seconds "
           "since the previous frame (default 1/fps). With height (m) and velocity (vx, vy, vz "
           "m/s, z up) also threshold (paper eq. 8, px per frame) and obstacle (eps > threshold, "
           "None when the fit failed).")
      .def("reset", &Flow::reset, "Forgets the previous frame: the next frame starts a new sequence.")
      .def_property_readonly("frames", &Flow::frames, "Frames given since construction or reset().")
      .def_property_readonly("fps", &Flow::fps)
      .def_property_readonly("preset", &Flow::preset_name, "The preset's name.")
      .def_property_readonly("backends", &Flow::backends, "The backend of each stage.")
      .def_property_readonly("device_resident", &Flow::device_resident,
                             "Whether the pipeline runs device-resident (fast, lk and fit on opencl).");
}

}  // namespace landsight::python
