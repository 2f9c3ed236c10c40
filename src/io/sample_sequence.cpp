#include "io/sample_sequence.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "core/rng.h"
#include "io/atomic_file.h"
#include "landsight/error.h"

namespace landsight::io {
namespace {

// Margin (texels) around the area the camera ever sees, so bilinear lookups never leave the
// texture.
constexpr int kTextureMargin = 8;
// The vertical swing repeats at most every kMaxPeriod s; the mean descent over the flight is at
// most kMaxDescent * h0.
constexpr double kMaxPeriod = 2.0;
constexpr double kMaxDescent = 0.2;

double smooth(double t) { return t * t * (3.0 - 2.0 * t); }

// Value noise: random values on a lattice of `cell` texels, smoothstep-interpolated.
void add_value_noise(std::vector<float>& acc, int w, int h, int cell, double amplitude, Rng& rng) {
  const int gw = w / cell + 2, gh = h / cell + 2;
  std::vector<float> lattice(static_cast<std::size_t>(gw) * gh);
  for (auto& v : lattice) v = static_cast<float>((rng.uniform() - 0.5) * 2.0 * amplitude);
  for (int y = 0; y < h; ++y) {
    const int gy = y / cell;
    const double fy = smooth(static_cast<double>(y % cell) / cell);
    for (int x = 0; x < w; ++x) {
      const int gx = x / cell;
      const double fx = smooth(static_cast<double>(x % cell) / cell);
      const auto at = [&](int i, int j) { return lattice[static_cast<std::size_t>(j) * gw + i]; };
      const double top = at(gx, gy) * (1 - fx) + at(gx + 1, gy) * fx;
      const double bottom = at(gx, gy + 1) * (1 - fx) + at(gx + 1, gy + 1) * fx;
      acc[static_cast<std::size_t>(y) * w + x] += static_cast<float>(top * (1 - fy) + bottom * fy);
    }
  }
}

double bilinear(const Image& tex, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  const double ax = u - x0, ay = v - y0;
  const auto px = [&](int x, int y) {
    x = std::clamp(x, 0, tex.width() - 1);
    y = std::clamp(y, 0, tex.height() - 1);
    return static_cast<double>(tex.at(x, y));
  };
  return (px(x0, y0) * (1 - ax) + px(x0 + 1, y0) * ax) * (1 - ay) +
         (px(x0, y0 + 1) * (1 - ax) + px(x0 + 1, y0 + 1) * ax) * ay;
}

}  // namespace

void SampleFlightParams::validate() const {
  require(frames >= 2 && frames <= 100000, "sample: frames = " + std::to_string(frames) + " is invalid: must be in 2..100000");
  require(width >= 16 && height >= 16 && width <= 8192 && height <= 8192,
          "sample: size " + std::to_string(width) + "x" + std::to_string(height) +
              " is invalid: width and height must be in 16..8192");
  camera.validate();
  require(std::isfinite(fps) && fps > 0, "sample: fps must be > 0");
  require(std::isfinite(h0) && h0 > 0, "sample: h0 must be > 0 m");
  // The height must stay well above the ground for the whole flight.
  const SampleFlightParams& self = *this;
  for (int i = 0; i < frames; ++i) {
    if (sample_state(self, i).z < 0.25 * h0) {
      throw Error("sample: the flight would descend below a quarter of its start height; use fewer frames");
    }
  }
}

SampleState sample_state(const SampleFlightParams& p, int frame) {
  const double t = frame / p.fps;
  const double duration = p.frames / p.fps;
  // Long flights repeat the 2 s swing and descend more gently, so the height stays in
  // [0.5 h0, h0] whatever the frame count.
  const double period = std::min(duration, kMaxPeriod);
  const double vz_mean = std::max(p.vz_mean, -kMaxDescent * p.h0 / duration);
  const double omega = 2.0 * std::numbers::pi / period;
  SampleState s;
  s.time = t;
  s.x = p.vx * t;
  s.y = p.vy * t;
  s.z = p.h0 + vz_mean * t - p.vz_amplitude / omega * (1.0 - std::cos(omega * t));
  s.vx = p.vx;
  s.vy = p.vy;
  s.vz = vz_mean - p.vz_amplitude * std::sin(omega * t);
  return s;
}

Image sample_texture(int width, int height, std::uint64_t seed) {
  Rng rng(seed * 0x2545F4914F6CDD1Dull + 0x9E3779B97F4A7C15ull);
  std::vector<float> acc(static_cast<std::size_t>(width) * height, 128.0f);
  // Coarse-to-fine noise: large-scale brightness variation plus fine grain for LK.
  const int cells[] = {64, 32, 16, 8, 4};
  const double amps[] = {40, 30, 22, 16, 10};
  for (int i = 0; i < 5; ++i) add_value_noise(acc, width, height, cells[i], amps[i], rng);
  // Discs (blob-like corners) and axis-aligned rectangles (sharp corners FAST responds to).
  const int discs = std::max(8, width * height / 900);
  for (int i = 0; i < discs; ++i) {
    const double cx = rng.uniform() * width, cy = rng.uniform() * height;
    const double r = 1.5 + rng.uniform() * 6.0;
    const float a = static_cast<float>((rng.uniform() - 0.5) * 160.0);
    const int x0 = std::max(0, static_cast<int>(cx - r - 1)), x1 = std::min(width - 1, static_cast<int>(cx + r + 1));
    const int y0 = std::max(0, static_cast<int>(cy - r - 1)), y1 = std::min(height - 1, static_cast<int>(cy + r + 1));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r) acc[static_cast<std::size_t>(y) * width + x] += a;
  }
  const int rects = std::max(8, width * height / 700);
  for (int i = 0; i < rects; ++i) {
    const int x0 = static_cast<int>(rng.below(static_cast<std::uint32_t>(width)));
    const int y0 = static_cast<int>(rng.below(static_cast<std::uint32_t>(height)));
    const int w = 3 + static_cast<int>(rng.below(18)), h = 3 + static_cast<int>(rng.below(18));
    const float a = static_cast<float>((rng.uniform() - 0.5) * 140.0);
    for (int y = y0; y < std::min(height, y0 + h); ++y)
      for (int x = x0; x < std::min(width, x0 + w); ++x) acc[static_cast<std::size_t>(y) * width + x] += a;
  }
  Image img(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const float v = acc[static_cast<std::size_t>(y) * width + x];
      img.at(x, y) = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  return img;
}

std::vector<Image> render_sample_flight(const SampleFlightParams& p) {
  p.validate();
  const Intrinsics cam = p.camera.resolved(p.width, p.height);
  const double g = p.h0 / cam.fx;  // texel size, m

  // The texel rectangle the camera sees over the whole flight (corners of every frame).
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  for (int i = 0; i < p.frames; ++i) {
    const SampleState s = sample_state(p, i);
    for (double px : {0.0, p.width - 1.0})
      for (double py : {0.0, p.height - 1.0}) {
        const double u = (s.x + (px - cam.cx) * s.z / cam.fx) / g;
        const double v = (-s.y + (py - cam.cy) * s.z / cam.fy) / g;
        umin = std::min(umin, u), umax = std::max(umax, u);
        vmin = std::min(vmin, v), vmax = std::max(vmax, v);
      }
  }
  const double u0 = std::floor(umin) - kTextureMargin, v0 = std::floor(vmin) - kTextureMargin;
  const int tw = static_cast<int>(std::ceil(umax - u0)) + kTextureMargin;
  const int th = static_cast<int>(std::ceil(vmax - v0)) + kTextureMargin;
  const Image texture = sample_texture(tw, th, p.seed);

  std::vector<Image> frames;
  frames.reserve(static_cast<std::size_t>(p.frames));
  for (int i = 0; i < p.frames; ++i) {
    const SampleState s = sample_state(p, i);
    Image img(p.width, p.height);
    for (int py = 0; py < p.height; ++py) {
      const double v = (-s.y + (py - cam.cy) * s.z / cam.fy) / g - v0;
      for (int px = 0; px < p.width; ++px) {
        const double u = (s.x + (px - cam.cx) * s.z / cam.fx) / g - u0;
        img.at(px, py) = static_cast<std::uint8_t>(std::clamp(std::lround(bilinear(texture, u, v)), 0L, 255L));
      }
    }
    frames.push_back(std::move(img));
  }
  return frames;
}

void write_sample_flight(const std::filesystem::path& outdir, const SampleFlightParams& p) {
  p.validate();
  std::error_code ec;
  std::filesystem::create_directories(outdir / "frames", ec);
  if (ec) throw Error("cannot create folder '" + (outdir / "frames").string() + "': " + ec.message());

  const std::vector<Image> frames = render_sample_flight(p);
  for (int i = 0; i < p.frames; ++i) {
    const Image& img = frames[static_cast<std::size_t>(i)];
    std::vector<unsigned char> bytes;
    const char* ext = "png";
    if (p.frame_format == SampleFrameFormat::uyvy) {
      ext = "uyvy";
      bytes.resize(static_cast<std::size_t>(img.width()) * img.height() * 2);
      unsigned char* d = bytes.data();
      for (int y = 0; y < img.height(); ++y) {
        const std::uint8_t* s = img.row(y);
        for (int x = 0; x < img.width(); ++x, d += 2) {
          d[0] = 128;  // U on even columns, V on odd: no colour
          d[1] = s[x];
        }
      }
    } else {
      const cv::Mat mat(img.height(), img.width(), CV_8UC1, const_cast<std::uint8_t*>(img.data()),
                        static_cast<std::size_t>(img.stride()));
      const bool pgm = p.frame_format == SampleFrameFormat::pgm;
      ext = pgm ? "pgm" : "png";
      const std::vector<int> flags = pgm ? std::vector<int>{cv::IMWRITE_PXM_BINARY, 1} : std::vector<int>{};
      if (!cv::imencode(pgm ? ".pgm" : ".png", mat, bytes, flags)) {
        throw Error("cannot encode frame " + std::to_string(i) + " as " + ext);
      }
    }
    char name[32];
    std::snprintf(name, sizeof name, "%05d.%s", i, ext);
    write_file_atomic(outdir / "frames" / name,
                      std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  }

  std::ostringstream log;
  log << "time,gyro_x,gyro_y,gyro_z,height,vx,vy,vz,frame,x,y,z\n";
  char row[256];
  for (int i = 0; i < p.frames; ++i) {
    const SampleState s = sample_state(p, i);
    std::snprintf(row, sizeof row, "%.9f,0,0,0,%.9f,%.9f,%.9f,%.9f,%d,%.9f,%.9f,%.9f\n", s.time, s.z,
                  s.vx, s.vy, s.vz, i, s.x, s.y, s.z);
    log << row;
  }
  write_file_atomic(outdir / "log.csv", log.str());
}

}  // namespace landsight::io
