// The C API's model handle: landsight::judge_frame (what `landsight predict` computes) on frames
// converted to the model's pixel format the way the command converts raw UYVY frames
// (io/sequence.h: UYVY -> grey, yuv or uyvy as it is; never bgr).
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <string>

#include "capi/capi_internal.h"
#include "landsight/judge.h"
#include "landsight/model.h"

struct ls_model {
  std::string error;  // the last call's message
  landsight::Model model;
  landsight::Backend backend = landsight::Backend::scalar;          // texton (K random positions)
  landsight::Backend segment_backend = landsight::Backend::scalar;  // segment (every position)
  landsight::FrameJudgement last;
  bool have_last = false;
  landsight::Image converted;  // the frame in the model's format, when it needs converting
};

namespace landsight::capi {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

ls_model_format format_code(PixelFormat f) {
  switch (f) {
    case PixelFormat::grey: return LS_MODEL_GREY;
    case PixelFormat::bgr: return LS_MODEL_BGR;
    case PixelFormat::yuv: return LS_MODEL_YUV;
    case PixelFormat::uyvy: return LS_MODEL_UYVY;
  }
  return LS_MODEL_GREY;
}

// `out` resized to w x h x channels (reusing its buffer when the shape is the same).
void ensure(Image& out, int w, int h, int channels) {
  if (out.width() != w || out.height() != h || out.channels() != channels) out = Image(w, h, channels);
}

// The frame as the model needs it: a view of the caller's buffer, or of `m.converted`.
ImageView model_view(ls_model& m, const ls_frame& frame) {
  const PixelFormat want = m.model.params.format;
  const std::string want_name(pixel_format_name(want));
  if (frame.format == LS_PIXEL_GREY) {
    if (want == PixelFormat::grey) return frame_view(frame);
    fail(LS_BAD_FRAME, "the model is a " + want_name +
                           " model: a grey frame has no colour to feed it (give a UYVY frame" +
                           (want == PixelFormat::bgr ? std::string(", and a bgr model cannot take that either)") : ")"));
  }
  // UYVY: U Y V Y per pixel pair.
  const int w = frame.width, h = frame.height;
  switch (want) {
    case PixelFormat::uyvy: return frame_view(frame);
    case PixelFormat::grey:
      ensure(m.converted, w, h, 1);
      for (int y = 0; y < h; ++y) {
        const std::uint8_t* s = frame.data + static_cast<std::size_t>(y) * frame.stride;
        std::uint8_t* d = m.converted.row(y);
        for (int x = 0; x < w; ++x) d[x] = s[2 * x + 1];
      }
      return m.converted.view();
    case PixelFormat::yuv:
      // Both pixels of a pair get the pair's U and V (io::uyvy_to_yuv).
      ensure(m.converted, w, h, 3);
      for (int y = 0; y < h; ++y) {
        const std::uint8_t* s = frame.data + static_cast<std::size_t>(y) * frame.stride;
        std::uint8_t* d = m.converted.row(y);
        for (int x = 0; x < w; x += 2) {
          const std::uint8_t u = s[2 * x], y0 = s[2 * x + 1], v = s[2 * x + 2], y1 = s[2 * x + 3];
          d[3 * x + 0] = y0;
          d[3 * x + 1] = u;
          d[3 * x + 2] = v;
          d[3 * x + 3] = y1;
          d[3 * x + 4] = u;
          d[3 * x + 5] = v;
        }
      }
      return m.converted.view();
    case PixelFormat::bgr: break;
  }
  fail(LS_BAD_FRAME,
       "the model is a bgr model: a UYVY frame cannot feed it (UYVY converts to grey, yuv or uyvy only; "
       "the inverse colour conversion is not one any landsight model was trained with)");
}

JudgeParams judge_params(const ls_judge_options& o) {
  if (o.grid_rows < 0 || o.grid_cols < 0 || ((o.grid_rows == 0) != (o.grid_cols == 0))) {
    fail(LS_INVALID_ARGUMENT, "grid " + std::to_string(o.grid_rows) + "x" + std::to_string(o.grid_cols) +
                                  " is invalid: rows and cols both >= 1, or both 0 for no grid");
  }
  if (o.patches < LS_EVERY_POSITION) {
    fail(LS_INVALID_ARGUMENT, "patches " + std::to_string(o.patches) +
                                  " is invalid: >= 1, 0 = the model's way, or LS_EVERY_POSITION (-1)");
  }
  if (!std::isnan(o.threshold) && !std::isfinite(o.threshold)) {
    fail(LS_INVALID_ARGUMENT, "threshold " + number_text(o.threshold) + " is invalid: finite, or NaN = the model's");
  }
  if (!std::isnan(o.height_m) && !(std::isfinite(o.height_m) && o.height_m > 0)) {
    fail(LS_INVALID_ARGUMENT, "height_m " + number_text(o.height_m) + " is invalid: must be > 0 m, or NaN = unknown");
  }
  if (!(std::isfinite(o.neighbour_weight) && o.neighbour_weight >= 0)) {
    fail(LS_INVALID_ARGUMENT, "neighbour_weight " + number_text(o.neighbour_weight) + " is invalid: finite and >= 0");
  }
  JudgeParams p;
  p.neighbour_weight = o.neighbour_weight;
  if (o.patches == LS_EVERY_POSITION) {
    p.every_position = true;
  } else if (o.patches > 0) {
    p.patches = o.patches;
  }
  p.seed = o.seed;
  p.grid_rows = o.grid_rows;
  p.grid_cols = o.grid_cols;
  if (!std::isnan(o.threshold)) p.threshold = o.threshold;
  if (!std::isnan(o.height_m)) p.height_m = o.height_m;
  p.camera.fx = o.fx;
  p.camera.fy = o.fy;
  p.camera.cx = o.cx;
  p.camera.cy = o.cy;
  with_status(LS_INVALID_ARGUMENT, [&] { p.validate(); });
  return p;
}

int tristate(const std::optional<bool>& b) { return b ? (*b ? 1 : 0) : LS_UNKNOWN; }

ls_judgement judgement_of(const Judgement& j) {
  ls_judgement out{};
  out.eps_hat = j.eps_hat;
  out.entropy = j.entropy;
  out.patches = static_cast<int>(j.patches);
  out.obstacle = tristate(j.obstacle);
  out.novelty = j.novelty ? *j.novelty : std::numeric_limits<double>::quiet_NaN();
  return out;
}

}  // namespace
}  // namespace landsight::capi

using namespace landsight;
using namespace landsight::capi;

extern "C" {

ls_status ls_model_load(const char* path, const char* backend, ls_model** out) {
  return guarded(nullptr, "ls_model_load", [&] {
    require_pointer(out, "out");
    require_pointer(path, "path");
    if (*path == '\0') fail(LS_INVALID_ARGUMENT, "path is empty");
    {
      std::ifstream in(path, std::ios::binary);
      if (!in) fail(LS_IO_ERROR, "cannot read model '" + std::string(path) + "': " + std::strerror(errno));
    }
    auto m = std::make_unique<ls_model>();
    m->backend = stage_backend("texton", backend);
    m->segment_backend = stage_backend("segment", backend);
    m->model = with_status(LS_BAD_MODEL, [&] { return load_model(path); });
    *out = m.release();
  });
}

void ls_model_destroy(ls_model* model) { delete model; }

ls_status ls_model_get_info(const ls_model* model, ls_model_info* info) {
  ls_model* m = const_cast<ls_model*>(model);  // only its message changes
  return guarded(m ? &m->error : nullptr, "ls_model_get_info", [&] {
    require_pointer(model, "model");
    require_pointer(info, "info");
    const Model& md = model->model;
    ls_model_info r{};
    r.format = format_code(md.params.format);
    r.textons = md.dictionary.textons;
    r.patch_size = md.dictionary.patch_size;
    r.patches_per_image = md.params.patches_per_image;
    r.has_classifier = md.naive_bayes ? 1 : 0;
    r.has_novelty = md.novelty ? 1 : 0;
    const std::optional<double> threshold = obstacle_threshold(md);
    r.has_threshold = threshold ? 1 : 0;
    r.threshold = threshold ? *threshold : kNaN;
    *info = r;
  });
}

ls_status ls_judge_options_init(ls_judge_options* options) {
  return guarded(nullptr, "ls_judge_options_init", [&] {
    require_pointer(options, "options");
    const Intrinsics camera;  // the paper preset's camera (presets/paper.toml [camera])
    ls_judge_options o{};
    o.grid_rows = 0;
    o.grid_cols = 0;
    o.patches = 0;
    o.seed = 1;
    o.threshold = kNaN;
    o.height_m = kNaN;
    o.fx = camera.fx;
    o.fy = camera.fy;
    o.cx = camera.cx;
    o.cy = camera.cy;
    o.neighbour_weight = JudgeParams{}.neighbour_weight;  // landsight's default rule
    *options = o;
  });
}

ls_status ls_judge(ls_model* model, const ls_frame* frame, const ls_judge_options* options, ls_frame_judgement* out) {
  return guarded(model ? &model->error : nullptr, "ls_judge", [&] {
    require_pointer(model, "model");
    require_pointer(out, "out");
    check_frame(frame);
    ls_judge_options defaults;
    if (options == nullptr) {
      ls_judge_options_init(&defaults);
      options = &defaults;
    }
    JudgeParams params = judge_params(*options);
    params.backend = model->backend;
    params.segment_backend = model->segment_backend;
    const ImageView image = model_view(*model, *frame);
    FrameJudgement fj = with_status(LS_BAD_FRAME, [&] { return judge_frame(model->model, image, params); });

    ls_frame_judgement r{};
    r.whole = judgement_of(fj.whole);
    r.threshold = fj.threshold ? *fj.threshold : kNaN;
    r.grid_rows = params.grid_rows;
    r.grid_cols = params.grid_cols;
    if (fj.landing) {
      const GridChoice& c = *fj.landing;
      r.has_landing = 1;
      r.landing.row = c.row;
      r.landing.col = c.col;
      r.landing.index = c.index;
      r.landing.safe = fj.threshold ? (c.no_safe_cell ? 0 : 1) : LS_UNKNOWN;
      r.landing.eps_hat = c.value;
      r.landing.offset_x_px = c.offset_x_px;
      r.landing.offset_y_px = c.offset_y_px;
      r.landing.move_x_m = params.height_m ? c.move_x_m : kNaN;
      r.landing.move_y_m = params.height_m ? c.move_y_m : kNaN;
      r.landing.risk = c.risk;
    }
    model->last = std::move(fj);
    model->have_last = true;
    *out = r;
  });
}

ls_status ls_judge_cell(const ls_model* model, int row, int col, ls_judgement* out) {
  ls_model* m = const_cast<ls_model*>(model);  // only its message changes
  return guarded(m ? &m->error : nullptr, "ls_judge_cell", [&] {
    require_pointer(model, "model");
    require_pointer(out, "out");
    if (!model->have_last) fail(LS_INVALID_ARGUMENT, "no judgement yet (call ls_judge first)");
    const FrameJudgement& fj = model->last;
    if (fj.cells.empty()) fail(LS_INVALID_ARGUMENT, "the last ls_judge had no grid");
    for (const CellJudgement& c : fj.cells) {
      if (c.row == row && c.col == col) {
        *out = judgement_of(c.judgement);
        return;
      }
    }
    fail(LS_INVALID_ARGUMENT, "cell (" + std::to_string(row) + ", " + std::to_string(col) +
                                  ") is outside the last judgement's " + std::to_string(fj.cells.back().row + 1) +
                                  "x" + std::to_string(fj.cells.back().col + 1) + " grid");
  });
}

const char* ls_model_last_error(const ls_model* model) {
  return model == nullptr ? ls_last_error() : model->error.c_str();
}

}  // extern "C"
