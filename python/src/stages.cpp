// backends(), corners() and track(): the registry and the fast and lk stages on numpy arrays.
#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "bindings.h"
#include "io/preset_file.h"
#include "landsight/fast.h"
#include "landsight/lk.h"

namespace landsight::python {
namespace {

constexpr const char* kStages[] = {"fast", "lk", "fit", "texton", "segment"};

py::list backends() {
  py::list out;
  for (Backend b : kAllBackends) {
    const BackendStatus s = backend_status(b);
    py::list stages;
    for (const char* stage : kStages) {
      if (stage_has_port(stage, b)) stages.append(stage);
    }
    py::dict d;
    d["name"] = std::string(backend_name(b));
    d["compiled"] = s.compiled;
    d["available"] = s.available;
    d["stages"] = stages;
    d["detail"] = s.detail;
    d["reason"] = s.available ? py::object(py::none()) : py::object(py::str(s.detail));
    out.append(d);
  }
  return out;
}

py::array_t<std::int32_t> corners(const py::handle& image, int threshold, bool nonmax,
                                  const py::handle& backend) {
  const ImageArg img = image_arg(image, "image");
  FastParams params;
  params.threshold = threshold;
  params.nonmax = nonmax;
  params.validate();
  const Backend b = stage_backend("fast", backend);
  std::vector<Corner> found;
  {
    py::gil_scoped_release release;
    auto stage = make_fast(b);
    stage->configure(img.view.shape(), params);
    const auto run = stage->run(img.view);
    found.assign(run.begin(), run.end());
    // The stage promises (y, x) order; sorting here makes this function's contract its own.
    std::sort(found.begin(), found.end(), [](const Corner& a, const Corner& c) {
      return a.y != c.y ? a.y < c.y : a.x < c.x;
    });
  }
  py::array_t<std::int32_t> out({static_cast<py::ssize_t>(found.size()), py::ssize_t{3}});
  auto r = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < found.size(); ++i) {
    const auto k = static_cast<py::ssize_t>(i);
    r(k, 0) = found[i].x;
    r(k, 1) = found[i].y;
    r(k, 2) = found[i].score;
  }
  return out;
}

py::tuple track(const py::handle& image0, const py::handle& image1, const py::handle& points,
                int window, int levels, const py::handle& backend) {
  const ImageArg img0 = image_arg(image0, "image0");
  const ImageArg img1 = image_arg(image1, "image1");
  if (!(img0.view.shape() == img1.view.shape())) {
    throw py::value_error("image0 and image1 differ in shape: " + shape_text(img0.array) + " and " +
                          shape_text(img1.array));
  }
  auto pts = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(points);
  if (!pts) {
    throw py::type_error("points must be an (N, 2) array of x, y in px (anything numpy.asarray "
                         "turns into numbers)");
  }
  if (!(pts.ndim() == 2 && pts.shape(1) == 2) && !(pts.ndim() == 1 && pts.shape(0) == 0)) {
    throw py::value_error("points must have shape (N, 2) (x, y in px), got " + shape_text(pts));
  }
  const auto n = static_cast<std::size_t>(pts.ndim() == 2 ? pts.shape(0) : 0);
  std::vector<Point2f> in(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float x = pts.data()[2 * i], y = pts.data()[2 * i + 1];
    if (!std::isfinite(x) || !std::isfinite(y)) {
      throw py::value_error("points[" + std::to_string(i) + "] = (" + std::to_string(x) + ", " +
                            std::to_string(y) + ") is not a valid position (must be finite)");
    }
    in[i] = {x, y};
  }
  // `landsight track`'s parameters: the default preset's, with the window and levels given.
  LkParams params = io::load_preset(io::kDefaultPreset).lk;
  params.window = window;
  params.levels = levels;
  params.max_points = std::max(params.max_points, static_cast<int>(n));
  params.validate();
  const Backend b = stage_backend("lk", backend);

  py::array_t<float> positions({static_cast<py::ssize_t>(n), py::ssize_t{2}});
  py::array_t<std::uint8_t> status(static_cast<py::ssize_t>(n));
  auto* out_xy = reinterpret_cast<Point2f*>(positions.mutable_data());
  static_assert(sizeof(Point2f) == 2 * sizeof(float));
  std::span<Point2f> tracked(out_xy, n);
  std::span<std::uint8_t> st(status.mutable_data(), n);
  std::fill(st.begin(), st.end(), std::uint8_t{0});
  std::fill(tracked.begin(), tracked.end(), Point2f{});
  {
    py::gil_scoped_release release;
    auto stage = make_lk(b);
    stage->configure(img0.view.shape(), params);
    if (n > 0) stage->run(img0.view, img1.view, in, tracked, st);
  }
  return py::make_tuple(positions, status);
}

}  // namespace

void register_stages(py::module_& m) {
  m.def("backends", &backends,
        "The backends of this build: a list of dicts with name, compiled (built in), available "
        "(usable on this machine now), stages (those with a port to it), detail (what it runs "
        "on, or why it is unavailable) and reason (None when available, else why not).");
  m.def("corners", &corners, py::arg("image"), py::arg("threshold") = 20, py::arg("nonmax") = true,
        py::arg("backend") = py::none(),
        "FAST-9 corners of a 2-D uint8 image: an int32 array (N, 3) of x, y, score, sorted by y "
        "then x; the same corners and scores as cv2.FastFeatureDetector (TYPE_9_16) with the "
        "same threshold and non-maximum suppression, and as `landsight corners --max-corners 0 "
        "--min-distance 0`.");
  m.def("track", &track, py::arg("image0"), py::arg("image1"), py::arg("points"),
        py::arg("window") = 21, py::arg("levels") = 3, py::arg("backend") = py::none(),
        "Pyramidal Lucas-Kanade tracking of points (N, 2) (x, y in px) from image0 to image1 "
        "(2-D uint8, the same shape), as `landsight track`: returns (positions float32 (N, 2), "
        "status uint8 (N,), 1 = tracked, 0 = lost: positions then meaningless).");
}

}  // namespace landsight::python
