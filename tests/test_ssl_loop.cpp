// The self-supervised loop on a synthetic flight with known obstacles.
//
// The scene (160x120 px, grey and a bgr variant): a fine, blobby ground texture that translates
// by kShift px per frame, and an obstacle (an 80x60 rectangle, 1/4 of the frame, of a coarse
// high-contrast block texture) that is closer to the camera and so translates 1.6x as fast
// (parallax), entering and leaving the view every kPeriod frames. Labels come from the
// geometry: an obstacle frame shows at least half of the obstacle's width; a frame that shows
// none is clear; frames in between are ambiguous and left out of the rates and AUCs.
// The log: height 1 m, speed 0.5 m/s (so eq. 8 gives ~0.16 px/frame); fx 200 px, 20 fps.
// The flight: a moving part (learning, then appearance), a hovering part (speed 0, no flow
// parallax: only appearance can see the obstacle), then a moving part over a third, unseen
// texture (stripes): the novelty rule must send the loop back to learning there, and only there.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "landsight/error.h"
#include "landsight/metrics.h"
#include "landsight/resample.h"
#include "landsight/ssl_loop.h"
#include "test_support.h"

namespace landsight {
namespace {

constexpr int kWidth = 160;
constexpr int kHeight = 120;
constexpr int kShift = 5;            // ground px per frame while moving
constexpr int kObstacleShift = 8;    // 1.6 x kShift
constexpr int kObstacleW = 80;
constexpr int kObstacleH = 60;
constexpr int kObstacleY = 30;
constexpr int kPeriod = 60;          // frames between obstacle entries
constexpr int kGroundW = 640;        // the ground wraps around after this many px
constexpr double kFocal = 200.0;
constexpr double kFps = 20.0;
constexpr double kHeightM = 1.0;
constexpr double kSpeed = kShift * kHeightM * kFps / kFocal;  // 0.5 m/s
constexpr int kMovingFrames = 240;
constexpr int kHoverSpots = 12;
constexpr int kHoverFramesPerSpot = 10;
constexpr int kUnseenFrames = 60;

enum class Label { clear, obstacle, ambiguous };

struct Scene {
  Image ground = test::textured_image(kGroundW, kHeight, 11);
  Image obstacle{kObstacleW, kObstacleH};
  Scene() {
    // Coarse blocks (10 px) of random level, fully high-contrast: very unlike the ground.
    std::uint32_t s = 12345;
    std::vector<int> levels(64);
    for (int& l : levels) {
      s = s * 1664525u + 1013904223u;
      l = (s >> 24) & 1 ? 30 + static_cast<int>((s >> 8) % 40) : 190 + static_cast<int>((s >> 8) % 50);
    }
    for (int y = 0; y < kObstacleH; ++y)
      for (int x = 0; x < kObstacleW; ++x) obstacle.at(x, y) = static_cast<std::uint8_t>(levels[(y / 10) * 8 + x / 10]);
  }
};

struct SynthFrame {
  Image grey;
  Label label = Label::clear;
  double speed = 0;
  bool hover = false;
  bool unseen = false;
  bool jump = false;  // the scene jumped since the previous frame (a new hover spot)
};

// ground_offset: px of ground scrolled; obstacle_x: the obstacle's left edge in the image.
SynthFrame render(const Scene& scene, int ground_offset, int obstacle_x) {
  SynthFrame f;
  f.grey = Image(kWidth, kHeight);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) f.grey.at(x, y) = scene.ground.at((x + ground_offset) % kGroundW, y);
  const int x0 = std::max(0, obstacle_x), x1 = std::min(kWidth, obstacle_x + kObstacleW);
  for (int y = kObstacleY; y < kObstacleY + kObstacleH; ++y)
    for (int x = x0; x < x1; ++x) f.grey.at(x, y) = scene.obstacle.at(x - obstacle_x, y - kObstacleY);
  const int visible = std::max(0, x1 - x0);
  f.label = visible == 0 ? Label::clear : visible >= kObstacleW / 2 ? Label::obstacle : Label::ambiguous;
  return f;
}

std::vector<SynthFrame> make_flight() {
  const Scene scene;
  std::vector<SynthFrame> frames;
  // Moving: the obstacle enters at the right edge at t = 0 (mod kPeriod) and leaves after
  // (kWidth + kObstacleW) / kObstacleShift = 30 frames: about half the frames show part of it.
  for (int t = 0; t < kMovingFrames; ++t) {
    SynthFrame f = render(scene, t * kShift, kWidth - (t % kPeriod) * kObstacleShift);
    f.speed = kSpeed;
    frames.push_back(std::move(f));
  }
  // Hovering: spots alternate between no obstacle and one at various positions, still.
  for (int spot = 0; spot < kHoverSpots; ++spot) {
    const int ground = 37 * spot + 3;
    const int obstacle_x = spot % 2 == 0 ? kWidth + 10 : (spot * 23) % (kWidth - kObstacleW);
    for (int i = 0; i < kHoverFramesPerSpot; ++i) {
      SynthFrame f = render(scene, ground, obstacle_x);
      f.hover = true;
      f.jump = i == 0;
      frames.push_back(std::move(f));
    }
  }
  // Unseen: diagonal stripes, moving.
  for (int t = 0; t < kUnseenFrames; ++t) {
    SynthFrame f;
    f.grey = Image(kWidth, kHeight);
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x) {
        const double phase = (x + t * kShift + 0.5 * y) * 2.0 * 3.14159265358979 / 14.0;
        f.grey.at(x, y) = static_cast<std::uint8_t>(128 + 100 * std::sin(phase) + ((x * 7 + y * 13) % 5));
      }
    f.speed = kSpeed;
    f.unseen = true;
    frames.push_back(std::move(f));
  }
  return frames;
}

// B, G, R from grey with a tint that differs between the ground's and the obstacle's grey
// ranges would leak labels; a fixed tint of the grey keeps the bgr task as hard as grey's.
Image to_bgr(const Image& grey) {
  Image bgr(grey.width(), grey.height(), 3);
  for (int y = 0; y < grey.height(); ++y)
    for (int x = 0; x < grey.width(); ++x) {
      const int v = grey.at(x, y);
      bgr.at(x, y, 0) = static_cast<std::uint8_t>(v * 3 / 4);
      bgr.at(x, y, 1) = static_cast<std::uint8_t>(v);
      bgr.at(x, y, 2) = static_cast<std::uint8_t>(255 - v / 2);
    }
  return bgr;
}

FlowConfig flow_config() {
  FlowConfig c;
  c.camera = Intrinsics{kFocal, kFocal, -1.0, -1.0};
  return c;
}

SslParams ssl_params(PixelFormat format) {
  SslParams p;
  p.texton_patches = 100;
  p.dictionary_frames = 20;
  p.min_samples = 60;
  p.retrain_interval = 20;
  p.entropy_frames = 10;
  p.dictionary.format = format;
  p.dictionary.textons = 20;
  p.dictionary.patch_size = 6;
  return p;
}

struct LoopRun {
  std::vector<SslDecision> decisions;
  std::optional<Model> model;
  int samples = 0;
  double nrmse = 0;
};

LoopRun run_loop(const std::vector<SynthFrame>& frames, PixelFormat format,
                 const std::optional<SslParams>& params = std::nullopt) {
  SelfSupervisedLoop loop;
  loop.configure({kWidth, kHeight}, flow_config(), params.value_or(ssl_params(format)));
  LoopRun run;
  std::int64_t number = 0;
  for (const SynthFrame& f : frames) {
    const Image bgr = format == PixelFormat::bgr ? to_bgr(f.grey) : Image();
    SslFrame in;
    in.grey = f.grey.view();
    in.appearance = format == PixelFormat::bgr ? bgr.view() : f.grey.view();
    in.number = number;
    in.dt = number == 0 ? 0.0 : 1.0 / kFps;
    in.height = kHeightM;
    in.speed = f.speed;
    in.position = std::array<double, 3>{static_cast<double>(number), 0.0, kHeightM};
    run.decisions.push_back(loop.process(in));
    ++number;
  }
  run.model = loop.model();
  run.samples = loop.samples();
  run.nrmse = loop.last_holdout_nrmse();
  return run;
}

void check_flight(PixelFormat format) {
  const std::vector<SynthFrame> frames = make_flight();
  const LoopRun run = run_loop(frames, format);
  const auto& d = run.decisions;
  const char* name = format == PixelFormat::bgr ? "bgr" : "grey";

  // Flow-based detection on the moving part (every valid pair, whatever the phase).
  std::vector<double> eps, eps_thr;
  std::vector<bool> truth;
  long obstacle_frames = 0, labelled = 0;
  Confusion flow_conf;
  const double flow_threshold = roughness_threshold(kSpeed, kHeightM, kFocal, kFps, {});
  for (int i = 1; i < kMovingFrames; ++i) {
    if (frames[i].label == Label::ambiguous || !d[i].flow_valid) continue;
    ++labelled;
    const bool positive = frames[i].label == Label::obstacle;
    obstacle_frames += positive;
    // The loop's threshold while learning: eq. 8 for this log (the same on every moving frame).
    const bool called = d[i].eps_star > flow_threshold;
    (called ? (positive ? flow_conf.tp : flow_conf.fp) : (positive ? flow_conf.fn : flow_conf.tn))++;
    eps.push_back(d[i].eps_star);
    truth.push_back(positive);
  }
  const double flow_auc = auc(eps, truth);

  // Phase switches.
  int to_appearance = -1, to_learning = -1;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (!d[i].switched) continue;
    if (d[i].phase == SslPhase::learning && to_appearance < 0) to_appearance = static_cast<int>(i);
    if (d[i].phase == SslPhase::appearance && to_learning < 0) to_learning = static_cast<int>(i);
  }

  // Appearance: eps-hat on every labelled appearance-phase frame of the known scene, and on the
  // hovering frames alone.
  std::vector<double> hat_all, hat_hover;
  std::vector<bool> truth_all, truth_hover;
  double hover_eps_max = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (frames[i].unseen || frames[i].label == Label::ambiguous || !d[i].have_model) continue;
    if (d[i].phase != SslPhase::appearance) continue;
    hat_all.push_back(d[i].eps_hat);
    truth_all.push_back(frames[i].label == Label::obstacle);
    if (frames[i].hover) {
      hat_hover.push_back(d[i].eps_hat);
      truth_hover.push_back(frames[i].label == Label::obstacle);
      if (d[i].flow_valid && !frames[i].jump) hover_eps_max = std::max(hover_eps_max, d[i].eps_star);
    }
  }
  // Entropy and novelty on the known scene (appearance frames) and on the unseen texture.
  double entropy_known = 0, entropy_unseen = 0, novelty_known = 0, novelty_unseen = 0;
  double novelty_known_max = 0;
  int n_known = 0, n_unseen = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (!d[i].have_model) continue;
    if (frames[i].unseen) {
      entropy_unseen += d[i].entropy, novelty_unseen += d[i].novelty, ++n_unseen;
    } else if (d[i].phase == SslPhase::appearance) {
      entropy_known += d[i].entropy, novelty_known += d[i].novelty, ++n_known;
      novelty_known_max = std::max(novelty_known_max, d[i].novelty);
    }
  }
  const double hat_auc = hat_all.size() > 1 ? auc(hat_all, truth_all) : 0.0;
  const double hover_auc = hat_hover.size() > 1 ? auc(hat_hover, truth_hover) : 0.0;
  std::printf(
      "ssl synthetic %s: flow TP %.3f FP %.3f AUC %.3f (%ld labelled moving pairs, %ld obstacle)\n"
      "  switch to appearance after frame %d (samples %d, holdout NRMSE %.3f, classifier %s, "
      "threshold %.3f); back to learning after frame %d\n"
      "  eps-hat AUC %.3f over %zu appearance frames, %.3f over %zu hovering frames (max hover "
      "eps* %.3f px)\n"
      "  mean entropy %.3f bits on the known scene, %.3f on the unseen texture\n"
      "  mean novelty %.2f on the known scene (max %.2f), %.2f on the unseen texture\n",
      name, flow_conf.tp_rate(), flow_conf.fp_rate(), flow_auc, labelled, obstacle_frames,
      to_appearance, to_appearance >= 0 ? d[to_appearance].samples : -1, run.nrmse,
      run.model && run.model->naive_bayes ? "yes" : "no",
      run.model && run.model->params.roughness_threshold ? *run.model->params.roughness_threshold : -1.0,
      to_learning, hat_auc, hat_all.size(), hover_auc, hat_hover.size(), hover_eps_max,
      n_known ? entropy_known / n_known : 0.0, n_unseen ? entropy_unseen / n_unseen : 0.0,
      n_known ? novelty_known / n_known : 0.0, novelty_known_max,
      n_unseen ? novelty_unseen / n_unseen : 0.0);

  EXPECT_GE(flow_conf.tp_rate(), 0.8);
  EXPECT_LE(flow_conf.fp_rate(), 0.25);
  ASSERT_GE(to_appearance, 0) << "never switched to the appearance phase";
  EXPECT_LT(to_appearance, kMovingFrames);
  ASSERT_TRUE(run.model.has_value());
  EXPECT_EQ(run.model->params.source, "landsight self-supervised loop");
  EXPECT_EQ(run.model->dictionary.format, format);
  EXPECT_GE(hat_auc, 0.8);
  // The obstacle flag of the appearance phase: eps-hat > the model's appearance threshold (at which
  // its training samples' eps-hat flags as many as their labels), which every appearance decision
  // applies; against the scene's truth it separates the classes.
  ASSERT_TRUE(run.model->params.appearance_threshold.has_value());
  const double appearance_threshold = *run.model->params.appearance_threshold;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (d[i].phase == SslPhase::appearance && d[i].have_model && !frames[i].unseen) {
      EXPECT_EQ(d[i].threshold, appearance_threshold) << i;
    }
  }
  const Confusion flag = confusion_at(hat_all, truth_all, appearance_threshold);
  const Confusion paper_rule =
      confusion_at(hat_all, truth_all, *run.model->params.roughness_threshold);
  std::printf("  appearance flag: threshold %.3f TP %.3f FP %.3f; eps* threshold %.3f: TP %.3f FP %.3f\n",
              appearance_threshold, flag.tp_rate(), flag.fp_rate(),
              *run.model->params.roughness_threshold, paper_rule.tp_rate(), paper_rule.fp_rate());
  EXPECT_GE(flag.tp_rate() - flag.fp_rate(), 0.5);
  ASSERT_FALSE(hat_hover.empty());
  EXPECT_GE(hover_auc, 0.8);
  // While hovering the flow sees nothing: the obstacle frames are flat to it.
  EXPECT_LT(hover_eps_max, 0.3);
  // The unseen stripes: the Gaussian Naive Bayes is over-confident out of distribution (both
  // class likelihoods are tiny, but their ratio is extreme), so the entropy stays ~0 and would
  // never send the loop back; the novelty does, as early as it can: after entropy_frames
  // consecutive unfamiliar frames from the first stripe frame on, and not before (the known
  // scene, hovering included, stays familiar).
  ASSERT_TRUE(run.model->novelty.has_value());
  EXPECT_LT(n_unseen ? entropy_unseen / n_unseen : 0.0, 0.8);
  EXPECT_LT(novelty_known / std::max(1, n_known), 1.0);  // measured 0.67
  // Single frames of the known scene may pass max_novelty (measured max 1.65), never a run of
  // entropy_frames of them (the first fallback is in the unseen part, asserted below).
  EXPECT_LT(novelty_known_max, 2.0);
  EXPECT_GT(novelty_unseen / std::max(1, n_unseen), 1.2 * ssl_params(format).max_novelty);  // measured 4.1
  const int first_unseen = kMovingFrames + kHoverSpots * kHoverFramesPerSpot;
  EXPECT_EQ(to_learning, first_unseen + ssl_params(format).entropy_frames - 1);
  ASSERT_GE(to_learning, 0);
  EXPECT_TRUE(d[static_cast<std::size_t>(to_learning)].unfamiliar);
  // Grid choice in the appearance phase (height known).
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (d[i].phase == SslPhase::appearance) {
      EXPECT_TRUE(d[i].grid.has_value()) << i;
    }
  }
}

TEST(SslLoop, SyntheticFlightGrey) { check_flight(PixelFormat::grey); }
TEST(SslLoop, SyntheticFlightBgr) { check_flight(PixelFormat::bgr); }

TEST(SslLoop, Deterministic) {
  std::vector<SynthFrame> frames = make_flight();
  frames.resize(kMovingFrames);
  const LoopRun a = run_loop(frames, PixelFormat::grey);
  const LoopRun b = run_loop(frames, PixelFormat::grey);
  ASSERT_EQ(a.decisions.size(), b.decisions.size());
  for (std::size_t i = 0; i < a.decisions.size(); ++i) {
    const SslDecision &x = a.decisions[i], &y = b.decisions[i];
    EXPECT_EQ(x.phase, y.phase) << i;
    EXPECT_EQ(x.eps_star, y.eps_star) << i;
    EXPECT_EQ(x.eps_hat, y.eps_hat) << i;
    EXPECT_EQ(x.entropy, y.entropy) << i;
    EXPECT_EQ(x.obstacle, y.obstacle) << i;
    EXPECT_EQ(x.samples, y.samples) << i;
    EXPECT_EQ(x.switched, y.switched) << i;
    EXPECT_EQ(x.safe_run.first, y.safe_run.first) << i;
    EXPECT_EQ(x.grid.has_value(), y.grid.has_value()) << i;
    if (x.grid && y.grid) {
      EXPECT_EQ(x.grid->index, y.grid->index) << i;
    }
  }
  ASSERT_TRUE(a.model && b.model);
  EXPECT_EQ(serialize_model(*a.model), serialize_model(*b.model));
}

TEST(SslLoop, ValidateNamesTheField) {
  auto expect_error = [](auto mutate, const char* field) {
    SslParams p;
    mutate(p);
    try {
      p.validate();
      ADD_FAILURE() << "no error for " << field;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  EXPECT_NO_THROW(SslParams{}.validate());
  expect_error([](SslParams& p) { p.texton_patches = 0; }, "texton_patches");
  expect_error([](SslParams& p) { p.min_samples = 1; }, "min_samples");
  expect_error([](SslParams& p) { p.holdout_fraction = 1.0; }, "holdout_fraction");
  expect_error([](SslParams& p) { p.max_nrmse = -1; }, "max_nrmse");
  expect_error([](SslParams& p) { p.max_entropy = 1.5; }, "max_entropy");
  expect_error([](SslParams& p) { p.entropy_frames = 0; }, "entropy_frames");
  expect_error([](SslParams& p) { p.min_speed = std::nan(""); }, "min_speed");
  expect_error([](SslParams& p) { p.fixed_threshold = 0; }, "fixed_threshold");
  expect_error([](SslParams& p) { p.grid_rows = 0; }, "grid_rows");
  expect_error([](SslParams& p) { p.threshold.dh = 0; }, "dh");
  expect_error([](SslParams& p) { p.regression.ridge = -1; }, "ridge");
  SelfSupervisedLoop loop;
  SslParams bad;
  bad.retrain_interval = 0;
  EXPECT_THROW(loop.configure({kWidth, kHeight}, flow_config(), bad), Error);
}

TEST(SslLoop, TrainNowNeedsSamples) {
  const std::vector<SynthFrame> frames = make_flight();
  SelfSupervisedLoop loop;
  SslParams p = ssl_params(PixelFormat::grey);
  p.min_samples = 1000;  // never switches by itself
  loop.configure({kWidth, kHeight}, flow_config(), p);
  EXPECT_THROW(loop.train_now(), Error);  // no dictionary yet
  for (int i = 0; i < 40; ++i) {
    SslFrame in;
    in.grey = in.appearance = frames[i].grey.view();
    in.number = i;
    in.dt = i == 0 ? 0.0 : 1.0 / kFps;
    in.height = kHeightM;
    in.speed = kSpeed;
    loop.process(in);
  }
  EXPECT_GT(loop.samples(), 0);
  try {
    loop.train_now();
    ADD_FAILURE() << "train_now accepted " << loop.samples() << " samples";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("min_samples"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(loop.model().has_value());
  EXPECT_EQ(loop.phase(), SslPhase::learning);
}

TEST(SslLoop, InitialModelStartsInAppearance) {
  std::vector<SynthFrame> frames = make_flight();
  frames.resize(kMovingFrames);
  const LoopRun trained = run_loop(frames, PixelFormat::grey);
  ASSERT_TRUE(trained.model);
  SelfSupervisedLoop loop;
  loop.configure({kWidth, kHeight}, flow_config(), ssl_params(PixelFormat::grey), trained.model);
  EXPECT_EQ(loop.phase(), SslPhase::appearance);
  SslFrame in;
  in.grey = in.appearance = frames[0].grey.view();
  in.height = kHeightM;
  const SslDecision d = loop.process(in);
  EXPECT_EQ(d.phase, SslPhase::appearance);
  EXPECT_TRUE(d.have_model);
  EXPECT_TRUE(d.grid.has_value());
  // Without a height there is no metric move, so no grid choice.
  in.height.reset();
  in.number = 1;
  in.dt = 1.0 / kFps;
  EXPECT_FALSE(loop.process(in).grid.has_value());
  // A model of another format than the params' is refused.
  EXPECT_THROW(loop.configure({kWidth, kHeight}, flow_config(), ssl_params(PixelFormat::bgr),
                              trained.model),
               Error);
}

// judge_every_position: the appearance phase judges as judge_frame does every position (the
// same eps-hat, cells and landing cell), while the entropy and the novelty stay those of the
// frame's K random patches; a model the loop trains carries the setting.
TEST(SslLoop, AppearanceJudgesEveryPositionLikeJudgeFrame) {
  std::vector<SynthFrame> frames = make_flight();
  frames.resize(kMovingFrames);
  const LoopRun trained = run_loop(frames, PixelFormat::grey);
  ASSERT_TRUE(trained.model);
  SslParams every = ssl_params(PixelFormat::grey);
  every.judge_every_position = true;
  SelfSupervisedLoop loop;
  loop.configure({kWidth, kHeight}, flow_config(), every, trained.model);
  SelfSupervisedLoop sampled;
  sampled.configure({kWidth, kHeight}, flow_config(), ssl_params(PixelFormat::grey), trained.model);
  SslFrame in;
  in.grey = in.appearance = frames[5].grey.view();
  in.height = kHeightM;
  in.number = 5;
  const SslDecision d = loop.process(in);
  const SslDecision k = sampled.process(in);

  JudgeParams jp;
  jp.every_position = true;
  jp.grid_rows = every.grid_rows;
  jp.grid_cols = every.grid_cols;
  jp.neighbour_weight = every.grid_neighbour_weight;
  jp.threshold = d.threshold;
  jp.height_m = kHeightM;
  jp.camera = flow_config().camera;
  const FrameJudgement j = judge_frame(*trained.model, frames[5].grey.view(), jp);
  EXPECT_EQ(j.whole.patches, static_cast<std::size_t>((kWidth - 5) * (kHeight - 5)));
  EXPECT_EQ(d.eps_hat, j.whole.eps_hat);
  EXPECT_NE(d.eps_hat, k.eps_hat);
  ASSERT_TRUE(d.grid && j.landing);
  EXPECT_EQ(d.grid->index, j.landing->index);
  EXPECT_EQ(d.grid->value, j.landing->value);
  EXPECT_EQ(d.entropy, k.entropy);
  EXPECT_EQ(d.novelty, k.novelty);

  LoopRun again = run_loop(frames, PixelFormat::grey, every);
  ASSERT_TRUE(again.model);
  EXPECT_TRUE(again.model->params.judge_every_position);
  EXPECT_FALSE(trained.model->params.judge_every_position);
}

TEST(SslLoop, AppearanceJudgesAtTheModelsGroundScale) {
  std::vector<SynthFrame> frames = make_flight();
  frames.resize(kMovingFrames);
  const LoopRun trained = run_loop(frames, PixelFormat::grey);
  ASSERT_TRUE(trained.model);
  // Every sample flew at kHeightM: that is the model's reference height.
  ASSERT_TRUE(trained.model->params.reference_height_m.has_value());
  EXPECT_EQ(*trained.model->params.reference_height_m, kHeightM);

  // A frame from twice the height is judged as that frame enlarged twice: the same decision as a
  // loop of twice the size, ground scale off, given the enlarged frame.
  SelfSupervisedLoop loop;
  loop.configure({kWidth, kHeight}, flow_config(), ssl_params(PixelFormat::grey), trained.model);
  const Image big = resample_image(frames[3].grey.view(), {2 * kWidth, 2 * kHeight});
  SelfSupervisedLoop reference;
  SslParams off = ssl_params(PixelFormat::grey);
  off.ground_scale = false;
  reference.configure({2 * kWidth, 2 * kHeight}, flow_config(), off, trained.model);
  SslFrame in;
  in.grey = in.appearance = frames[3].grey.view();
  in.height = 2 * kHeightM;
  SslFrame in_big;
  in_big.grey = in_big.appearance = big.view();
  in_big.height = 2 * kHeightM;
  const SslDecision d = loop.process(in);
  const SslDecision r = reference.process(in_big);
  EXPECT_EQ(d.eps_hat, r.eps_hat);
  EXPECT_EQ(d.novelty, r.novelty);
  ASSERT_TRUE(d.grid.has_value() && r.grid.has_value());
  EXPECT_EQ(d.grid->index, r.grid->index);
  // ... and the same frame at the reference height is judged as it is.
  SelfSupervisedLoop native;
  native.configure({kWidth, kHeight}, flow_config(), off, trained.model);
  in.height = kHeightM;
  in.number = 1;
  in.dt = 1.0 / kFps;
  loop.process(in);  // back at the reference height (the texton stage reconfigured)
  in.number = 2;
  const SslDecision a = loop.process(in);
  const SslDecision b = native.process(in);
  EXPECT_EQ(a.eps_hat, b.eps_hat);
}

TEST(SslLoop, HighEntropyFallsBackToLearning) {
  std::vector<SynthFrame> frames = make_flight();
  frames.resize(kMovingFrames);
  const LoopRun trained = run_loop(frames, PixelFormat::grey);
  ASSERT_TRUE(trained.model && trained.model->naive_bayes);
  // Two identical classes with equal priors: posterior 0.5, entropy 1 bit on every histogram.
  Model uncertain = *trained.model;
  const NaiveBayes& nb = *uncertain.naive_bayes;
  uncertain.naive_bayes =
      nb.density() == NaiveBayesDensity::histogram
          ? NaiveBayes::from_histogram_parameters({0.5, 0.5}, {10, 10}, nb.bins(), nb.low(), nb.width(),
                                                  {nb.probability(0), nb.probability(0)})
          : NaiveBayes::from_parameters({0.5, 0.5}, {10, 10}, {nb.mean(0), nb.mean(0)},
                                        {nb.variance(0), nb.variance(0)});
  SslParams p = ssl_params(PixelFormat::grey);
  SelfSupervisedLoop loop;
  loop.configure({kWidth, kHeight}, flow_config(), p, uncertain);
  int back = -1;
  for (int i = 0; i < 40 && back < 0; ++i) {
    SslFrame in;
    in.grey = in.appearance = frames[i].grey.view();
    in.number = i;
    in.dt = i == 0 ? 0.0 : 1.0 / kFps;
    in.height = kHeightM;
    in.speed = kSpeed;
    const SslDecision d = loop.process(in);
    EXPECT_NEAR(d.entropy, 1.0, 1e-9);
    if (d.switched) back = i;
  }
  // entropy_frames consecutive unfamiliar frames, then learning again.
  EXPECT_EQ(back, p.entropy_frames - 1);
  EXPECT_EQ(loop.phase(), SslPhase::learning);
}

}  // namespace
}  // namespace landsight
