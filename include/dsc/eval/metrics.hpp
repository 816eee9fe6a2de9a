#pragma once
// Metrics of the place-recognition protocol, computed exactly as scikit-learn does:
//   precision_recall_curve(labels, scores) (sklearn >= 1.1: every distinct score value is a
//   threshold, ties are one threshold), F1max, Extended Precision (Ferrarini et al. 2020),
//   average precision; and top-k recall of the retrieval protocol.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace dsc::eval {

// sklearn's layout: precision and recall have thresholds.size() + 1 entries; entry k (k <
// thresholds.size()) is the operating point "score >= thresholds[k]"; thresholds ascend, recall
// descends, and the last entry is sklearn's sentinel (precision 1, recall 0) with no threshold.
struct PrCurve {
  std::vector<double> precision;
  std::vector<double> recall;
  std::vector<double> thresholds;
  std::size_t positives = 0;
  std::size_t negatives = 0;

  std::size_t points() const { return thresholds.size(); }  // real operating points
};

// labels: 1 positive, 0 negative. Scores: higher = more likely positive; -inf allowed (never
// matched), NaN is an error. Throws dsc::Error on size mismatch, empty input or NaN.
PrCurve precision_recall_curve(const std::vector<double>& scores, const std::vector<int>& labels);

struct PairMetrics {
  double f1_max = 0.0;
  double f1_threshold = 0.0;   // the highest threshold reaching f1_max (score >= threshold)
  double f1_precision = 0.0;   // operating point of f1_max
  double f1_recall = 0.0;
  double ep = 0.0;             // (P_R0 + R_P100) / 2
  double p_r0 = 0.0;           // precision at the lowest recall (the highest threshold)
  double r_p100 = 0.0;         // highest recall at precision 1; 0 when p_r0 < 1
  double average_precision = 0.0;  // sklearn's average_precision_score: sum (R_k - R_k+1) P_k
  double auc_trapezoid = 0.0;      // sklearn's auc(recall, precision), sentinel included
  std::size_t positives = 0;
  std::size_t negatives = 0;
};

// F1 = 2PR/(P+R), 0 where P+R = 0 (sklearn's nan_to_num), maximised over the real points.
PairMetrics pair_metrics(const PrCurve& curve);
inline PairMetrics pair_metrics(const std::vector<double>& scores, const std::vector<int>& labels) {
  return pair_metrics(precision_recall_curve(scores, labels));
}

// SSC-compatible `score label` files (one pair a line, %.9g). read_score_label throws
// dsc::Error naming the file and line on malformed input; "nan" reads as NaN, "-inf" as -inf.
void write_score_label(const std::filesystem::path& path, const std::vector<double>& scores,
                       const std::vector<int>& labels);
void read_score_label(const std::filesystem::path& path, std::vector<double>& scores,
                      std::vector<int>& labels);

// Top-k recall: for each query with at least one true match, whether one of its first k ranked
// candidates is a true match. ranked[q] holds candidate frame ids best first; is_match(q, id).
struct RecallAtK {
  std::size_t queries = 0;  // queries with a true match in the database
  std::size_t hits = 0;
  double recall() const { return queries ? static_cast<double>(hits) / static_cast<double>(queries) : 0.0; }
};

}  // namespace dsc::eval
