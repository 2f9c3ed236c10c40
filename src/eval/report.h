// The evaluation's outputs: OUTDIR/paper-experiments.json (every number), OUTDIR/
// paper-experiments.md (our numbers beside the paper's, with the reasons where they differ) and
// OUTDIR/paper-experiments/*.png (ROC curves, roughness traces, segmentation maps), each file
// written atomically. These depend only on the results, never on how long the run took or how
// it was spread; the measured times go to OUTDIR/paper-experiments-timing.md and .json.
#pragma once

#include <filesystem>
#include <string>

#include "eval/experiments.h"

namespace landsight::eval {

struct ReportContext {
  std::string command;      // the command line that produced the results
  std::string preset;       // preset name
  std::uint64_t seed = 1;
  int appearance_patches = 0;
  int kfold = 9;
  double train_fraction = 0.8;
  int parts = 1;            // > 1: merged from that many `--shard` parts (timing file only)
};

void write_report(const std::filesystem::path& outdir, const EvalResults& results,
                  const EvalOptions& options, const ReportContext& context);

}  // namespace landsight::eval
