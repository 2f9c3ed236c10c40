// The entropy and the novelty as detectors of unfamiliar frames (see novelty_eval.h).
#include "eval/novelty_eval.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>

#include "eval/appearance_eval.h"
#include "eval/experiments.h"
#include "eval/parallel.h"
#include "eval/statistics.h"
#include "landsight/metrics.h"
#include "landsight/novelty.h"

namespace landsight::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

NoveltyScores novelty_scores(const std::vector<SceneRecord>& records, const std::vector<FrameRef>& train,
                      const std::vector<FrameRef>& own, const std::vector<FrameRef>& novel,
                      const EvalOptions& options) {
  return novelty_scores(records, train_appearance(records, train, options.appearance), train, own,
                        novel, options);
}

NoveltyScores novelty_scores(const std::vector<SceneRecord>& records, const AppearanceModel& model,
                             const std::vector<FrameRef>& train, const std::vector<FrameRef>& own,
                             const std::vector<FrameRef>& novel, const EvalOptions& options) {
  AtlasHistograms histograms(model.dictionary);
  // The novelty learns from what the regression learned from (the loop's samples), in time
  // order scene by scene, so its calibration blocks are stretches of flight.
  std::vector<std::vector<float>> q;
  for (const FrameRef& ref : train) {
    const SceneRecord& rec = records[static_cast<std::size_t>(ref.scene)];
    const FrameRecord& r = rec.frames[static_cast<std::size_t>(ref.frame)];
    if (r.flow_valid && r.moving) q.push_back(histograms.histogram(rec, ref.frame));
  }
  const NoveltyModel novelty = NoveltyModel::fit(q, options.record.preset.ssl.novelty);
  NoveltyScores s;
  s.classifier = model.naive_bayes.has_value();
  auto judge = [&](const std::vector<FrameRef>& frames, std::vector<double>& h, std::vector<double>& n) {
    for (const FrameRef& ref : frames) {
      const std::vector<float>& hist = histograms.histogram(records[static_cast<std::size_t>(ref.scene)], ref.frame);
      h.push_back(model.naive_bayes ? entropy(model.naive_bayes->posterior(hist)) : kNaN);
      n.push_back(novelty.score(hist));
    }
  };
  judge(own, s.entropy_own, s.novelty_own);
  judge(novel, s.entropy_novel, s.novelty_novel);
  return s;
}

double separation_auc(const std::vector<double>& own, const std::vector<double>& novel) {
  if (own.empty() || novel.empty()) return kNaN;
  std::vector<double> scores = own;
  scores.insert(scores.end(), novel.begin(), novel.end());
  for (double v : scores)
    if (!std::isfinite(v)) return kNaN;
  std::vector<bool> positive(own.size(), false);
  positive.resize(scores.size(), true);
  return auc(scores, positive);
}

double share_above(const std::vector<double>& v, double threshold) {
  if (v.empty()) return kNaN;
  long n = 0;
  for (double x : v) n += x > threshold ? 1 : 0;
  return static_cast<double>(n) / static_cast<double>(v.size());
}

namespace {

double mean_finite(const std::vector<double>& v) {
  double s = 0;
  long n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x, ++n;
  return n ? s / static_cast<double>(n) : kNaN;
}

NoveltyRow make_row(const std::string& env, const std::string& test,
                    const std::vector<NoveltyScores>& folds, double threshold) {
  NoveltyRow row;
  row.train_environment = env;
  row.test = test;
  row.folds = static_cast<int>(folds.size());
  std::vector<double> auc_h, auc_n, h_own, h_novel, n_own, n_novel;
  for (const NoveltyScores& f : folds) {
    if (f.classifier) auc_h.push_back(separation_auc(f.entropy_own, f.entropy_novel));
    auc_n.push_back(separation_auc(f.novelty_own, f.novelty_novel));
    h_own.insert(h_own.end(), f.entropy_own.begin(), f.entropy_own.end());
    h_novel.insert(h_novel.end(), f.entropy_novel.begin(), f.entropy_novel.end());
    n_own.insert(n_own.end(), f.novelty_own.begin(), f.novelty_own.end());
    n_novel.insert(n_novel.end(), f.novelty_novel.begin(), f.novelty_novel.end());
  }
  row.own_frames = static_cast<int>(n_own.size());
  row.novel_frames = static_cast<int>(n_novel.size());
  row.auc_entropy = mean_finite(auc_h);
  row.auc_novelty = mean_finite(auc_n);
  row.mean_entropy_own = mean_finite(h_own);
  row.mean_entropy_novel = mean_finite(h_novel);
  row.median_novelty_own = n_own.empty() ? kNaN : median(n_own);
  row.median_novelty_novel = n_novel.empty() ? kNaN : median(n_novel);
  row.p95_novelty_own = n_own.empty() ? kNaN : percentile(n_own, 95.0);
  row.own_above = share_above(n_own, threshold);
  row.novel_above = share_above(n_novel, threshold);
  return row;
}

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, v);
  return text;
}

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

std::vector<NoveltyRow> novelty_experiments(const std::vector<SceneRecord>& records,
                                            const EvalOptions& options, double threshold) {
  std::map<std::string, std::vector<int>> by_env;
  for (std::size_t i = 0; i < records.size(); ++i) by_env[records[i].environment].push_back(static_cast<int>(i));
  // Work items: per environment one "other environment" model (when there is another), then one
  // model per left-out scene.
  struct Item {
    std::string env;
    int held = -1;  // -1: the other-environment model
    std::vector<FrameRef> train, own, novel;
  };
  std::vector<Item> items;
  for (const auto& [env, idx] : by_env) {
    if (by_env.size() > 1) {
      Item it;
      it.env = env;
      const Fold f = time_split(records, idx, options.train_fraction, env);
      it.train = f.train;
      it.own = f.test;
      for (const auto& [other, other_idx] : by_env) {
        if (other == env) continue;
        for (int s : other_idx) {
          const std::vector<FrameRef> all = all_frames(records, s);
          it.novel.insert(it.novel.end(), all.begin(), all.end());
        }
      }
      items.push_back(std::move(it));
    }
    if (idx.size() >= 3) {
      for (int held : idx) {
        std::vector<int> rest;
        for (int s : idx)
          if (s != held) rest.push_back(s);
        Item it;
        it.env = env;
        it.held = held;
        const Fold f = time_split(records, rest, options.train_fraction, env);
        it.train = f.train;
        it.own = f.test;
        it.novel = all_frames(records, held);
        items.push_back(std::move(it));
      }
    }
  }
  std::vector<NoveltyScores> scores(items.size());
  parallel_for(static_cast<int>(items.size()), options.jobs, [&](int i) {
    const Item& it = items[static_cast<std::size_t>(i)];
    scores[static_cast<std::size_t>(i)] = novelty_scores(records, it.train, it.own, it.novel, options);
  });
  std::vector<NoveltyRow> rows;
  for (const auto& [env, idx] : by_env) {
    std::vector<NoveltyScores> other, unseen;
    std::string other_names;
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (items[i].env != env) continue;
      (items[i].held < 0 ? other : unseen).push_back(scores[i]);
    }
    for (const auto& [o, oi] : by_env)
      if (o != env) other_names += (other_names.empty() ? "" : ", ") + o;
    if (!other.empty()) rows.push_back(make_row(env, "other environment (" + other_names + ")", other, threshold));
    if (!unseen.empty()) rows.push_back(make_row(env, "unseen scenes (K-fold 2)", unseen, threshold));
  }
  return rows;
}

std::string novelty_markdown(const std::vector<NoveltyRow>& rows, double threshold) {
  std::ostringstream md;
  md << "## Novelty: does the model know it is somewhere new?\n\n"
        "The paper's signal for \"this looks unfamiliar, learn again\" is the Naive Bayes "
        "entropy; landsight's is the novelty of the frame's histogram (its Mahalanobis distance "
        "to the training histograms, 1 = the 95th percentile of held-out training frames; "
        "`landsight/novelty.h`). Each is scored by the AUC of separating unfamiliar frames from "
        "held-out frames of the training environment (trained on the first part of every scene, "
        "held out: the rest): the frames of the other environment, and (K-fold 2) every frame of "
        "a scene left out of training, averaged over the scenes. Above 0.5 the signal rises on "
        "unfamiliar ground, as it should; under 0.5 it falls.\n\n"
        "| trained on | unfamiliar frames | models | held-out / unfamiliar frames | AUC entropy | "
        "AUC novelty | mean entropy held-out / unfamiliar | median novelty held-out / unfamiliar "
        "| novelty 95th percentile held-out | novelty > " << fixed(threshold, 2) << ": held-out / unfamiliar |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const NoveltyRow& r : rows) {
    md << "| " << r.train_environment << " | " << r.test << " | " << r.folds << " | "
       << r.own_frames << " / " << r.novel_frames << " | " << fixed(r.auc_entropy, 2) << " | "
       << fixed(r.auc_novelty, 2) << " | " << fixed(r.mean_entropy_own, 3) << " / "
       << fixed(r.mean_entropy_novel, 3) << " | " << fixed(r.median_novelty_own, 2) << " / "
       << fixed(r.median_novelty_novel, 2) << " | " << fixed(r.p95_novelty_own, 2) << " | "
       << fixed(100 * r.own_above, 1) << " % / "
       << fixed(100 * r.novel_above, 1) << " % |\n";
  }
  md << "\nWhy the entropy is no novelty signal: it measures how close a histogram lies to the "
        "boundary between the two classes, not how far it lies from the training data. With "
        "Gaussian densities (`ssl.naive_bayes_density = \"gaussian\"`) a frame of another "
        "environment is far from both class means; the two log likelihoods then differ by a "
        "large amount, the posterior saturates and the entropy goes to 0: it falls on unfamiliar "
        "ground (AUC well under 0.5). With the paper's histogram densities (the default) a value "
        "outside a feature's training range counts in its end bin, so an unfamiliar frame reads "
        "like the familiar frames nearest to it, and the entropy neither falls nor rises much "
        "(AUC near 0.5). The self-supervised loop therefore goes back to learning on the novelty (`ssl.max_novelty`, "
        "here " << fixed(threshold, 2) << "), the paper's entropy rule (`ssl.max_entropy`) "
        "beside it.\n\n";
  return md.str();
}

nlohmann::json novelty_json(const std::vector<NoveltyRow>& rows, double threshold) {
  nlohmann::json arr = nlohmann::json::array();
  for (const NoveltyRow& r : rows) {
    arr.push_back({{"train", r.train_environment}, {"test", r.test}, {"models", r.folds},
                   {"own_frames", r.own_frames}, {"novel_frames", r.novel_frames},
                   {"auc_entropy", number(r.auc_entropy)}, {"auc_novelty", number(r.auc_novelty)},
                   {"mean_entropy_own", number(r.mean_entropy_own)},
                   {"mean_entropy_novel", number(r.mean_entropy_novel)},
                   {"median_novelty_own", number(r.median_novelty_own)},
                   {"median_novelty_novel", number(r.median_novelty_novel)},
                   {"p95_novelty_own", number(r.p95_novelty_own)},
                   {"own_above", number(r.own_above)}, {"novel_above", number(r.novel_above)}});
  }
  return {{"threshold", threshold}, {"rows", arr}};
}

}  // namespace landsight::eval
