// `landsight demo`: the whole idea in under a minute, on nothing but the binary: renders the
// built-in demo flight (a pass over obstacles, then a hover), runs the self-supervised loop on
// it (learning from flow while moving, appearance only while hovering), and prints the decisions
// and the per-stage processing times; writes the segmentation map and the landing overlay.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "cli/cli_common.h"
#include "cli/overlay.h"
#include "cli/synth_common.h"
#include "io/atomic_file.h"
#include "io/segment_map.h"
#include "landsight/error.h"
#include "landsight/judge.h"
#include "landsight/landing.h"
#include "landsight/segment.h"
#include "landsight/ssl_loop.h"
#include "synth/builtin_scenes.h"
#include "synth/flight.h"

namespace landsight::cli {
namespace {

struct DemoOptions {
  std::string outdir = "demo-output";
  std::string scene = "demo";
  std::string textures, backend;
  PresetOptions preset;
  bool progress = false;
};

// Share of obstacle pixels of the renderer's mask in a cell.
double cell_obstacle_share(const Image& mask, const CellRect& c) {
  long hit = 0;
  for (int y = c.y; y < c.y + c.height; ++y)
    for (int x = c.x; x < c.x + c.width; ++x) hit += mask.at(x, y) != 0;
  return static_cast<double>(hit) / (static_cast<double>(c.width) * c.height);
}

// The renderer's truth drawn over the landing picture: the obstacles' outlines in magenta, and
// on the chosen cell whether it is free.
void draw_truth(cv::Mat& picture, const Image& mask, const std::optional<CellRect>& chosen, bool free) {
  cv::Mat m(mask.height(), mask.width(), CV_8UC1);
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x) m.at<std::uint8_t>(y, x) = mask.at(x, y) != 0 ? 255 : 0;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(m, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  const double sx = static_cast<double>(picture.cols) / mask.width();
  const double sy = static_cast<double>(picture.rows) / mask.height();
  for (auto& c : contours)
    for (cv::Point& p : c) p = cv::Point(static_cast<int>(p.x * sx), static_cast<int>(p.y * sy));
  cv::drawContours(picture, contours, -1, cv::Scalar(255, 0, 255), 1, cv::LINE_AA);
  if (chosen) {
    const std::string text = free ? "truth: free" : "truth: OBSTACLE";
    cv::putText(picture, text,
                {static_cast<int>((chosen->x + 3) * sx), static_cast<int>((chosen->y + chosen->height - 6) * sy)},
                cv::FONT_HERSHEY_SIMPLEX, 0.5 * sx, free ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255), 2,
                cv::LINE_AA);
  }
}

std::string ms(double seconds, long n, int digits = 2) {
  return n > 0 ? fixed(1000.0 * seconds / static_cast<double>(n), digits) : std::string("-");
}

int run_demo(const DemoOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<synth::NamedScene> scenes = synth::resolve_scenes(o.scene);
  require(scenes.size() == 1, "demo: '" + o.scene + "' must be one scene");
  const synth::Scene& scene = scenes.front().scene;
  io::Preset preset = resolve_preset(o.preset);
  preset.validate();
  SslParams params = preset.ssl_params();
  // The rendered camera's thresholds (the scene's [detect]): the preset's floor is a real
  // camera's flat-ground roughness, ten times the renderer's.
  params.threshold.dh = scene.detect.dh;
  params.min_threshold = scene.detect.min_threshold;
  require(params.dictionary.format == PixelFormat::bgr || params.dictionary.format == PixelFormat::grey,
          "demo: the preset's appearance format must be bgr or grey");

  synth::TextureLibrary textures(resolve_texture_search(o.textures), scene.seed);
  synth::FlightRenderer flight(scene, textures);
  // Learn over the whole pass: the first training attempt comes when the samples of all but the
  // last retrain interval of the moving frames are in (the loop's own rule then decides), so
  // the appearance phase is the hover, as the demo's story goes.
  int moving_frames = 0;
  for (int f = 0; f < flight.frame_count(); ++f) {
    const synth::FlightState st = synth::flight_state(scene.flight, f / scene.fps);
    moving_frames += std::hypot(st.velocity[0], st.velocity[1]) >= params.min_speed;
  }
  params.min_samples = std::max(params.min_samples, moving_frames - params.dictionary_frames -
                                                        2 * params.retrain_interval);
  FlowConfig flow;
  flow.fast = preset.fast;
  flow.select = preset.select;
  flow.lk = preset.lk;
  flow.fit = preset.fit;
  flow.camera = flight.camera();
  flow.fast_backend = stage_backend("fast", "", o.backend);
  flow.lk_backend = stage_backend("lk", "", o.backend);
  flow.fit_backend = stage_backend("fit", "", o.backend);
  const Backend segment_backend = stage_backend("segment", "", o.backend);
  params.texton_backend = stage_backend("texton", "", o.backend);
  params.segment_backend = stage_backend("segment", "", o.backend);
  SelfSupervisedLoop loop;
  loop.configure(scene.image, flow, params);

  std::cout << "landsight demo: scene '" << scene.name << "' (" << scene.description << "), "
            << flight.frame_count() << " frames " << scene.image.width << "x" << scene.image.height
            << " at " << fixed(scene.fps, 0) << " fps\n\n"
            << "frame  time   phase       eps*    thr     eps-hat  entropy  decision\n";
  const bool show = o.progress || ::isatty(STDERR_FILENO) == 1;
  synth::SynthFrame frame, previous;
  bool have_previous = false;
  SslDecision last{};
  synth::SynthFrame last_frame;
  double render_s = 0;
  int switched_at = -1, obstacles_flow = 0, obstacles_appearance = 0, learning = 0, appearance = 0;
  // The appearance judgements against the renderer's truth (an obstacle in view or not).
  int appearance_right = 0, appearance_obstacle_truth = 0, appearance_obstacle_right = 0;
  // The hover's frames (too slow for eps*), kept to judge them by appearance should the loop
  // not have switched by then.
  std::vector<synth::SynthFrame> hover;
  while (true) {
    const auto t0 = std::chrono::steady_clock::now();
    if (!flight.next(frame)) break;
    render_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    SslFrame in;
    in.grey = frame.grey.view();
    in.appearance = params.dictionary.format == PixelFormat::bgr ? frame.bgr.view() : frame.grey.view();
    in.number = frame.index;
    in.dt = have_previous ? 1.0 / scene.fps : 0.0;
    if (have_previous) {
      const GyroRates& a = previous.state.gyro;
      const GyroRates& b = frame.state.gyro;
      in.gyro = GyroRates{(a.wx + b.wx) / 2, (a.wy + b.wy) / 2, (a.wz + b.wz) / 2};
    }
    in.height = frame.state.pose.z;
    in.speed = std::hypot(frame.state.velocity[0], frame.state.velocity[1]);
    in.position = std::array<double, 3>{frame.state.pose.x, frame.state.pose.y, frame.state.pose.z};
    const SslDecision d = loop.process(in);
    (d.phase == SslPhase::learning ? learning : appearance)++;
    if (d.obstacle) (d.phase == SslPhase::learning ? obstacles_flow : obstacles_appearance)++;
    if (*in.speed < params.min_speed && d.phase == SslPhase::learning) hover.push_back(frame);
    if (d.phase == SslPhase::appearance) {
      appearance_right += d.obstacle == frame.obstacle_in_view;
      appearance_obstacle_truth += frame.obstacle_in_view;
      appearance_obstacle_right += frame.obstacle_in_view && d.obstacle;
    }
    if (d.switched && switched_at < 0) switched_at = frame.index;
    if (frame.index % 30 == 0 || d.switched || frame.index + 1 == flight.frame_count()) {
      char line[160];
      std::snprintf(line, sizeof line, "%5d  %5.2f  %-10s  %6s  %6s  %7s  %7s  %s%s\n", frame.index,
                    frame.state.time, std::string(ssl_phase_name(d.phase)).c_str(),
                    d.flow_valid ? fixed(d.eps_star, 3).c_str() : "-", fixed(d.threshold, 3).c_str(),
                    d.have_model ? fixed(d.eps_hat, 3).c_str() : "-",
                    d.have_model ? fixed(d.entropy, 2).c_str() : "-",
                    d.obstacle ? "OBSTACLE" : "safe",
                    d.switched ? "   <- model learned, switching to appearance" : "");
      std::cout << line;
    }
    if (show) std::fprintf(stderr, "\rdemo: frame %d/%d", frame.index + 1, flight.frame_count());
    last = d;
    previous = frame;
    have_previous = true;
  }
  if (show) std::fprintf(stderr, "\n");
  last_frame = previous;

  // No model passed the loop's held-out check by the hover: train on every sample collected
  // (the loop's forced training, as `landsight train` does) and judge the hover's frames with it,
  // saying so, so that the hover is still judged by appearance alone.
  std::optional<Model> forced;
  std::vector<CellJudgement> forced_cells;  // the last hover frame's cells, when forced
  if (!loop.model() && !hover.empty() && loop.samples() >= params.min_samples) {
    try {
      forced = loop.train_now();
    } catch (const Error& e) {
      std::cout << "\nCould not train a model for the hover: " << e.what() << "\n";
    }
  }
  if (forced) {
    std::cout << "\nNo model passed the loop's held-out check (NRMSE "
              << fixed(loop.last_holdout_nrmse(), 2) << " > " << params.max_nrmse
              << "); trained on all " << loop.samples() << " samples to judge the "
              << hover.size() << " hover frames by appearance alone.\n";
    JudgeParams jp;
    // The model's way of judging (every position with the landsight preset, else K patches).
    jp.grid_rows = params.grid_rows;
    jp.grid_cols = params.grid_cols;
    jp.neighbour_weight = params.grid_neighbour_weight;
    jp.camera = flight.camera();
    jp.backend = params.texton_backend;
    jp.segment_backend = params.segment_backend;
    for (const synth::SynthFrame& h : hover) {
      jp.seed = params.seed + static_cast<std::uint64_t>(h.index);
      jp.height_m = h.state.pose.z;
      const FrameJudgement j = judge_frame(
          *forced, params.dictionary.format == PixelFormat::bgr ? h.bgr.view() : h.grey.view(), jp);
      const bool obstacle = j.whole.obstacle.value_or(false);
      ++appearance;
      --learning;
      if (obstacle) ++obstacles_appearance;
      appearance_right += obstacle == h.obstacle_in_view;
      appearance_obstacle_truth += h.obstacle_in_view;
      appearance_obstacle_right += h.obstacle_in_view && obstacle;
      last.phase = SslPhase::appearance;
      last.have_model = true;
      last.eps_hat = j.whole.eps_hat;
      last.entropy = j.whole.entropy;
      last.obstacle = obstacle;
      last.threshold = j.threshold.value_or(last.threshold);
      last.grid = j.landing;
      forced_cells = j.cells;
    }
    last_frame = hover.back();
  }
  const std::optional<Model>& used_model = loop.model() ? loop.model() : forced;

  const StageTimes t = loop.times();
  // Frames that judge the grid label K patches per cell besides the frame's K (one texton run).
  const long patches_per_frame =
      t.appearance_frames > 0 ? std::lround(static_cast<double>(t.texton_patches) / static_cast<double>(t.appearance_frames)) : 0;
  std::cout << "\nPer-stage processing time on this machine (ms per frame; paper: AR.Drone 2, ARM "
               "Cortex-A8):\n\n"
            << "| stage | backend | landsight | paper |\n|---|---|---|---|\n"
            << "| corner detection | " << backend_name(flow.fast_backend) << " | "
            << ms(t.corner_detection, t.flow_frames) << " | 14.04 |\n"
            << "| corner tracking | " << backend_name(flow.lk_backend) << " | "
            << ms(t.tracking, t.flow_frames) << " | 4.01 |\n"
            << "| flow fitting | " << backend_name(flow.fit_backend) << " | "
            << ms(t.flow_fitting, t.flow_frames, 3) << " | 2.01 |\n"
            << "| optical flow total | | "
            << ms(t.corner_detection + t.tracking + t.flow_fitting, t.flow_frames) << " | 20.06 |\n"
            << "| texton distribution ("
            << (params.judge_every_position ? "every position, " + std::to_string(patches_per_frame) + " per frame"
                                            : std::to_string(patches_per_frame) + " patches per frame")
            << ", grid cells included) | "
            << (params.judge_every_position ? "segment/" + std::string(backend_name(params.segment_backend))
                                            : std::string(backend_name(params.texton_backend)))
            << " | "
            << ms(t.texton_distribution, t.appearance_frames, 3) << " | 15.13 |\n"
            << "| regression | host | " << ms(t.regression, t.appearance_frames, 4) << " | 0.01 |\n"
            << "| appearance total | | " << ms(t.texton_distribution + t.regression, t.appearance_frames, 3)
            << " | 15.14 |\n\n"
            << "Rendering: " << ms(render_s, flight.frame_count(), 1) << " ms per frame (not part of "
            << "the pipeline).\n\n";

  std::cout << "Decisions: " << learning << " frames learning from flow (" << obstacles_flow
            << " with an obstacle), " << appearance << " frames from appearance alone ("
            << obstacles_appearance << " with an obstacle); ";
  if (switched_at >= 0) {
    std::cout << "the model was learned at frame " << switched_at << ".\n";
  } else if (forced) {
    std::cout << "no model passed the held-out check, the hover was judged with the model "
                 "trained on all samples.\n";
  } else {
    std::cout << "no model was accepted (held-out NRMSE above " << params.max_nrmse << ").\n";
  }
  if (appearance > 0) {
    std::cout << "Renderer's truth: " << appearance_right << " of " << appearance
              << " appearance judgements right (" << appearance_obstacle_truth
              << " frames with an obstacle in view, " << appearance_obstacle_right
              << " of them flagged; " << appearance - appearance_obstacle_truth
              << " clear, " << (appearance_right - appearance_obstacle_right)
              << " of them judged safe).\n";
  }
  std::optional<CellRect> chosen_cell;
  bool chosen_free = false;
  if (last.grid && !last.grid->no_safe_cell && last.grid->index >= 0) {
    const std::vector<CellRect> cells =
        grid_cells(scene.image.width, scene.image.height, params.grid_rows, params.grid_cols);
    chosen_cell = cells[static_cast<std::size_t>(last.grid->index)];
    const double share = cell_obstacle_share(last_frame.mask, *chosen_cell);
    chosen_free = share == 0.0;
    std::cout << "Renderer's truth: the landing cell is "
              << (chosen_free ? std::string("free of obstacles")
                              : "NOT free (" + fixed(100.0 * share, 1) + " % of it is an obstacle)")
              << "; free cells in view:";
    int free_cells = 0;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (cell_obstacle_share(last_frame.mask, cells[c]) == 0.0) {
        std::cout << " " << c;
        ++free_cells;
      }
    }
    std::cout << (free_cells == 0 ? " none" : "") << ".\n";
  }
  if (last.grid) {
    if (last.grid->no_safe_cell) {
      std::cout << "Landing: every cell of the " << params.grid_rows << "x" << params.grid_cols
                << " grid looks rough: no safe place in view.\n";
    } else {
      std::cout << "Landing: cell " << last.grid->index << " of the " << params.grid_rows << "x"
                << params.grid_cols << " grid, move " << fixed(last.grid->move_x_m, 2) << " m right, "
                << fixed(last.grid->move_y_m, 2) << " m down in the image (eps-hat "
                << fixed(last.grid->value, 3) << ").\n";
    }
  } else if (last.safe_run.found()) {
    std::cout << "Landing: middle of the longest safe run, at (" << fixed(last.safe_run.landing[0], 2)
              << ", " << fixed(last.safe_run.landing[1], 2) << ") m.\n";
  }

  // Outputs: the segmentation map and the landing overlay of the last frame.
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(o.outdir, ec);
  if (ec || !fs::is_directory(o.outdir)) throw Error("cannot create folder '" + o.outdir + "'");
  const cv::Mat bgr(last_frame.bgr.height(), last_frame.bgr.width(), CV_8UC3,
                    const_cast<std::uint8_t*>(last_frame.bgr.data()));
  std::vector<std::string> written;
  if (used_model) {
    const Model& model = *used_model;
    auto stage = make_segment(segment_backend);
    SegmentParams sp = preset.segment;
    stage->configure(scene.image, model.dictionary, model.regression, sp);
    const SegmentGrid grid = stage->grid();
    std::vector<float> map(static_cast<std::size_t>(grid.rows) * grid.cols);
    stage->run(params.dictionary.format == PixelFormat::bgr ? last_frame.bgr.view() : last_frame.grey.view(), map);
    io::SegmentMapRender render;
    render.threshold = last.threshold;
    render.mark_no_data = true;
    render.alpha = 0.6;
    const fs::path seg = fs::path(o.outdir) / "segmentation.png";
    const cv::Mat map_image = io::render_segment_map(
        map, io::SegmentMapGeometry{scene.image, grid, sp.window, sp.stride}, render, bgr);
    cv::Mat with_legend;
    cv::vconcat(map_image, io::anchored_legend(last.threshold, map_image.cols), with_legend);
    io::write_png_atomic(seg, with_legend);
    written.push_back(seg.string());
  }
  const fs::path landing = fs::path(o.outdir) / "landing.png";
  // With the forced model the cells' values are judge_frame's (drawn below), not the overlay's
  // own draw of patches.
  cv::Mat landing_picture = overlay_image(bgr,
                                          forced ? ImageView{}
                                          : params.dictionary.format == PixelFormat::bgr
                                              ? last_frame.bgr.view()
                                              : last_frame.grey.view(),
                                          last_frame.index, last, used_model, params);
  {
    const double sx = static_cast<double>(landing_picture.cols) / scene.image.width;
    const double sy = static_cast<double>(landing_picture.rows) / scene.image.height;
    for (const CellJudgement& c : forced_cells) {
      cv::putText(landing_picture, fixed(c.judgement.eps_hat, 3),
                  {static_cast<int>((c.rect.x + 4) * sx), static_cast<int>((c.rect.y + 28) * sy)},
                  cv::FONT_HERSHEY_SIMPLEX, 0.45 * sx, cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
    }
  }
  draw_truth(landing_picture, last_frame.mask, chosen_cell, chosen_free);
  io::write_png_atomic(landing, landing_picture);
  written.push_back(landing.string());
  std::cout << "\nWrote";
  for (const std::string& w : written) std::cout << " " << w;
  std::cout << " (in " << fixed(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1)
            << " s).\n";
  return 0;
}

}  // namespace

void add_demo_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand("demo", "Render a flight, learn from flow, land by appearance");
  cmd->footer(
      "Renders the built-in demo flight (scenes/demo.toml: a pass over a meadow with cars and "
      "trees, then a hover beside a car), runs the self-supervised loop on it (learning the "
      "appearance model from the flow's roughness while moving, then appearance alone while "
      "hovering), prints the decisions and the per-stage processing times beside the paper's, "
      "and writes OUTDIR/segmentation.png (sliding-window roughness of the last frame, light = "
      "obstacle, on the scale anchored on the threshold, borders without a window hatched) and "
      "OUTDIR/landing.png (the 3x3 landing grid, chosen cell in green, the renderer's obstacles "
      "outlined in magenta). From the renderer's truth it prints how many appearance "
      "judgements were right and whether the landing cell is free.");
  cmd->add_option("-o,--output", o->outdir, "Output folder (created if missing)")->capture_default_str();
  cmd->add_option("--scene", o->scene, "Scene file or built-in name")->capture_default_str();
  cmd->add_option("--backend", o->backend,
                  backend_option_help("every stage (a stage without a port to a named backend runs scalar, and says so)"));
  cmd->add_option("--textures", o->textures, "Folder with fetched textures, or 'procedural'")
      ->type_name("DIR|procedural");
  add_preset_options(*cmd, o->preset);
  cmd->add_flag("--progress", o->progress, "Show progress on stderr even when not a terminal");
  cmd->callback([o, &action] { action = [o] { return run_demo(*o); }; });
}

}  // namespace landsight::cli
