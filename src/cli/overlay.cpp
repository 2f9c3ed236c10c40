// Decision overlays (see overlay.h).
#include "cli/overlay.h"

#include <algorithm>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "cli/appearance_common.h"
#include "cli/cli_common.h"
#include "landsight/judge.h"
#include "landsight/landing.h"

namespace landsight::cli {

cv::Mat overlay_image(const cv::Mat& background, const ImageView& appearance, long number,
                      const SslDecision& d, const std::optional<Model>& model,
                      const SslParams& params) {
  cv::Mat img;
  if (background.channels() == 1) {
    cv::cvtColor(background, img, cv::COLOR_GRAY2BGR);
  } else {
    img = background.clone();
  }
  const std::vector<CellRect> cells = grid_cells(img.cols, img.rows, params.grid_rows, params.grid_cols);
  const double font = std::max(0.3, img.cols / 900.0);
  // Judging every position (ssl.judge), the cells' values are those of every position, as the
  // loop's landing choice used them (judge_frame counts the same label grid).
  std::optional<FrameJudgement> every;
  if (params.judge_every_position && d.have_model && model && appearance.width >= model->dictionary.patch_size &&
      appearance.height >= model->dictionary.patch_size) {
    JudgeParams jp;
    jp.every_position = true;
    jp.grid_rows = params.grid_rows;
    jp.grid_cols = params.grid_cols;
    jp.threshold = d.threshold;
    jp.segment_backend = params.segment_backend;
    every = judge_frame(*model, appearance, jp);
  }
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const CellRect& c = cells[i];
    const bool chosen = d.grid && !d.grid->no_safe_cell && d.grid->index == static_cast<int>(i);
    cv::rectangle(img, cv::Rect(c.x, c.y, c.width, c.height),
                  chosen ? cv::Scalar(0, 220, 0) : cv::Scalar(200, 200, 200), chosen ? 3 : 1);
    if (d.have_model && model && appearance.width > 0 &&
        c.width >= model->dictionary.patch_size && c.height >= model->dictionary.patch_size) {
      // Per-cell eps-hat: every position, or the cell's K patches drawn as the loop draws them
      // (the same values its landing choice used).
      double v = 0.0;
      if (every && i < every->cells.size()) {
        v = every->cells[i].judgement.eps_hat;
      } else {
        std::vector<PatchPosition> pos(static_cast<std::size_t>(params.texton_patches));
        draw_patch_positions(c.x, c.y, c.width, c.height, model->dictionary.patch_size,
                             grid_cell_seed(params.seed, number, static_cast<int>(i)), pos);
        v = model->regression.predict(texton_histogram(appearance, model->dictionary, pos, params.texton_backend));
      }
      cv::putText(img, fixed(v, 3), cv::Point(c.x + 4, c.y + c.height / 2), cv::FONT_HERSHEY_SIMPLEX, font,
                  v > d.threshold ? cv::Scalar(0, 0, 255) : cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
    }
  }
  std::string line = "frame " + std::to_string(d.frame) + "  " + std::string(ssl_phase_name(d.phase));
  line += d.obstacle ? "  OBSTACLE" : "  safe";
  cv::putText(img, line, cv::Point(4, static_cast<int>(14 * font / 0.35)), cv::FONT_HERSHEY_SIMPLEX, font,
              d.obstacle ? cv::Scalar(0, 0, 255) : cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
  return img;
}

}  // namespace landsight::cli
