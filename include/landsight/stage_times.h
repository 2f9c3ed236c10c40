// Wall-clock time spent per pipeline stage, accumulated over the frames processed, laid out like
// the paper's processing-time table: the flow half (corner detection = FAST + selection,
// tracking = pyramid + LK, flow fitting = de-rotation + RANSAC fit) and the appearance half
// (texton distribution of the frame and its grid cells, regression). Measured with std::chrono::steady_clock around
// each stage call; the clock reads cost ~tens of ns, negligible beside the stages.
#pragma once

namespace landsight {

struct StageTimes {
  double corner_detection = 0.0;     // s, summed
  double tracking = 0.0;
  double flow_fitting = 0.0;
  long flow_frames = 0;              // frame pairs that ran the flow half
  // s, summed: the frame's texton run, its K patches and, while hovering at a known height, the
  // grid cells' K patches each (one batched run: one wait on OpenCL).
  double texton_distribution = 0.0;
  long texton_patches = 0;           // patches those runs labelled, summed
  double regression = 0.0;
  long appearance_frames = 0;        // frames that computed eps-hat
};

}  // namespace landsight
