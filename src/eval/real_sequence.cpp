// Divergence and false positives on a real flat-ground sequence (see real_sequence.h).
#include "eval/real_sequence.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "io/flight_log.h"
#include "io/image_io.h"
#include "io/sequence.h"
#include "eval/statistics.h"
#include "landsight/error.h"
#include "landsight/flow_pipeline.h"
#include "landsight/metrics.h"

namespace landsight::eval {
RealSequenceResult evaluate_real_sequence(const RealSequenceOptions& options,
                                          const io::Preset& preset) {
  RealSequenceResult out;
  namespace fs = std::filesystem;
  if (options.folder.empty() || !fs::is_directory(options.folder / "frames") ||
      !fs::is_regular_file(options.folder / "mocap.csv")) {
    out.reason = "no real sequence: '" + options.folder.string() +
                 "' does not hold frames/ and mocap.csv";
    return out;
  }
  out.available = true;
  const io::FlightLog log = io::FlightLog::read(options.folder / "mocap.csv");
  io::Sequence seq = io::Sequence::open(options.folder / "frames");
  std::map<long, const io::LogEntry*> by_frame;
  for (const auto& e : log.entries()) {
    if (e.frame) by_frame[*e.frame] = &e;
  }
  // Smoothed -vz / z and horizontal speed at a frame number (centred moving average: the
  // velocities are central differences of positions, noisy).
  struct Motion {
    double div = 0, speed = 0, height = 0;
  };
  const auto motion = [&](long frame) -> std::optional<Motion> {
    const auto it = by_frame.find(frame);
    if (it == by_frame.end() || !it->second->height || !it->second->velocity) return std::nullopt;
    double vz = 0, vx = 0, vy = 0;
    int n = 0;
    for (long f = frame - options.smooth_half_width; f <= frame + options.smooth_half_width; ++f) {
      const auto jt = by_frame.find(f);
      if (jt == by_frame.end() || !jt->second->velocity) continue;
      vx += (*jt->second->velocity)[0];
      vy += (*jt->second->velocity)[1];
      vz += (*jt->second->velocity)[2];
      ++n;
    }
    const double h = *it->second->height;
    return Motion{-(vz / n) / h, std::hypot(vx / n, vy / n), h};
  };

  FlowConfig config;
  config.fast = preset.fast;
  config.select = preset.select;
  config.lk = preset.lk;
  config.fit = preset.fit;
  const SslParams ssl = preset.ssl_params();
  out.min_threshold = ssl.min_threshold;

  io::Frame prev, next;
  require(seq.next(prev), "eval: the real sequence has no frames");
  const Shape shape{prev.grey.cols, prev.grey.rows};
  config.camera = Intrinsics{options.focal_px, options.focal_px, -1.0, -1.0}.resolved(
      shape.width, shape.height);
  FlowPipeline pipeline;
  pipeline.configure(shape, config);
  std::vector<double> all_eps;
  while (seq.next(next)) {
    const FramePairFlow r =
        pipeline.process(io::grey_view(prev.grey), io::grey_view(next.grey), 1.0 / options.fps,
                         std::nullopt, static_cast<std::uint64_t>(prev.index));
    ++out.pairs;
    if (r.fit.valid) {
      ++out.valid;
      all_eps.push_back(r.fit.eps);
      if (const auto m = motion(prev.number)) {
        double eq8 = 0.0;
        if (m->height > ssl.threshold.dh) {
          eq8 = roughness_threshold(m->speed, m->height, options.focal_px, options.fps,
                                    ssl.threshold);
        }
        const double threshold = std::max(eq8, ssl.min_threshold);
        out.detections += r.fit.eps > threshold;
        out.detections_eq8_only += r.fit.eps > eq8;
        out.div.push_back(r.divergence);
        out.expected_div.push_back(m->div);
        out.eps.push_back(r.fit.eps);
        out.threshold.push_back(threshold);
      }
    }
    prev = std::move(next);
    next = io::Frame{};
  }
  out.compared = static_cast<int>(out.div.size());
  if (out.compared >= 2) {
    out.div_correlation = pearson(out.expected_div, out.div);
    out.div_gain = gain_through_origin(out.expected_div, out.div).slope;
  }
  out.eps_median = percentile(all_eps, 50);
  out.eps_p95 = percentile(all_eps, 95);
  if (out.compared > 0) {
    out.fp_rate = static_cast<double>(out.detections) / out.compared;
    out.fp_rate_eq8_only = static_cast<double>(out.detections_eq8_only) / out.compared;
  }
  return out;
}

}  // namespace landsight::eval
