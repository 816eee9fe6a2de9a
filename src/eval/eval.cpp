#include "dsc/eval/eval.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/eval/plot.hpp"
#include "dsc/trajectory.hpp"

namespace dsc::eval {

namespace {

std::string f3(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}
std::string g(double v, const char* f) {
  char b[48];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

void ensure_dir(const std::filesystem::path& p) {
  std::error_code ec;
  std::filesystem::create_directories(p, ec);
  if (ec) throw file_error(p.string(), "cannot create folder: " + ec.message());
}

ProgressFn phase(const ProgressFactory& f, const std::string& name) { return f ? f(name) : ProgressFn{}; }

// Columns in first-seen order, rows likewise.
template <class Row, class Seq, class Meth>
void order(const std::vector<Row>& rows, Seq seq, Meth meth, std::vector<std::string>& cols,
           std::vector<std::string>& names) {
  for (const auto& r : rows) {
    if (std::find(cols.begin(), cols.end(), seq(r)) == cols.end()) cols.push_back(seq(r));
    if (std::find(names.begin(), names.end(), meth(r)) == names.end()) names.push_back(meth(r));
  }
}

}  // namespace

const char* to_string(PerturbSide side) { return side == PerturbSide::Both ? "both" : "query"; }

PerturbSide perturb_side_from_string(const std::string& s) {
  if (s == "both") return PerturbSide::Both;
  if (s == "query") return PerturbSide::Query;
  throw Error("perturbation side must be both or query, not '" + s + "'");
}

namespace {
// Yaw (degrees) of LiDAR pose b in LiDAR pose a's frame.
double true_relative_yaw_deg(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
  const Eigen::Matrix3d r = a.topLeftCorner<3, 3>().transpose() * b.topLeftCorner<3, 3>();
  return std::atan2(r(1, 0), r(0, 0)) * 180.0 / 3.14159265358979323846;
}

// |estimated - true| relative yaw of every positive pair (degrees, wrapped to [0, 180]); empty
// when the method gives no estimate.
std::vector<double> yaw_errors(const Method& method, const std::vector<Descriptor>& qdesc,
                               const std::vector<Descriptor>& ddesc, const EvalSequence& seq) {
  std::vector<double> out;
  const Trajectory& traj = seq.source->trajectory();
  for (const auto& p : seq.pairs) {
    if (p.label != 1 || p.query >= qdesc.size() || p.database >= ddesc.size()) continue;
    const auto yaw = method.relative_yaw(qdesc[p.query], ddesc[p.database]);
    if (!yaw) return {};
    double e = *yaw * 180.0 / 3.14159265358979323846 -
               true_relative_yaw_deg(traj.lidar_pose(p.query), traj.lidar_pose(p.database));
    e -= 360.0 * std::round(e / 360.0);
    out.push_back(std::abs(e));
  }
  return out;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) -
                                                    (q > 0 ? 1 : 0));
  return v[i];
}
}  // namespace

std::string yaw_error_table(const PairEvalResult& r) {
  std::string out;
  for (std::size_t m = 0; m < r.methods.size(); ++m) {
    std::vector<double> all;
    std::string row = "| " + r.methods[m];
    bool any = false;
    for (const auto& cell : r.cells[m]) {
      any = any || !cell.yaw_errors_deg.empty();
      all.insert(all.end(), cell.yaw_errors_deg.begin(), cell.yaw_errors_deg.end());
      char buf[64];
      if (cell.yaw_errors_deg.empty())
        std::snprintf(buf, sizeof buf, " | –");
      else
        std::snprintf(buf, sizeof buf, " | %.1f / %.1f", percentile(cell.yaw_errors_deg, 0.5),
                      percentile(cell.yaw_errors_deg, 0.95));
      row += buf;
    }
    if (!any) continue;
    char buf[64];
    std::snprintf(buf, sizeof buf, " | %.1f / %.1f |\n", percentile(all, 0.5), percentile(all, 0.95));
    out += row + buf;
  }
  if (out.empty()) return out;
  std::string head = "| Methods";
  std::string rule = "|---";
  for (const auto& s : r.sequences) {
    head += " | " + s;
    rule += "|---";
  }
  return head + " | All |\n" + rule + "|---|\n" + out;
}

PairEvalResult run_pair_evaluation(const std::vector<EvalSequence>& sequences, const std::vector<MethodEntry>& methods,
                                   const PairEvalOptions& options, const ProgressFactory& progress) {
  PairEvalResult res;
  res.perturbation = options.describe.perturbation;
  res.side = options.side;
  for (const auto& m : methods) res.methods.push_back(m.name);
  for (const auto& s : sequences) res.sequences.push_back(s.label);
  res.cells.assign(methods.size(), std::vector<CellResult>(sequences.size()));
  const std::string tag = res.perturbation.tag();
  const bool query_only = options.side == PerturbSide::Query && res.perturbation.active();

  for (std::size_t s = 0; s < sequences.size(); ++s) {
    const auto& seq = sequences[s];
    if (!seq.source) throw Error("sequence '" + seq.label + "' has no frame source", Error::Kind::Internal);
    if (seq.pairs.empty()) throw Error("sequence '" + seq.label + "' has no pairs to evaluate");
    std::vector<std::vector<Descriptor>> qdesc, ddesc;
    DescribeStats st, st2;
    if (!query_only) {
      qdesc = describe_frames(*seq.source, seq.id, methods, frames_of(seq.pairs), options.describe,
                              phase(progress, seq.label + " describe"), &st);
    } else {
      std::vector<Pair> q, d;
      std::vector<std::uint32_t> qf, df;
      for (const auto& p : seq.pairs) {
        qf.push_back(p.query);
        df.push_back(p.database);
      }
      auto uniq = [](std::vector<std::uint32_t>& v) {
        std::sort(v.begin(), v.end());
        v.erase(std::unique(v.begin(), v.end()), v.end());
      };
      uniq(qf);
      uniq(df);
      DescribeOptions plain = options.describe;
      plain.perturbation = PerturbConfig{};
      ddesc = describe_frames(*seq.source, seq.id, methods, df, plain, phase(progress, seq.label + " describe db"), &st2);
      qdesc = describe_frames(*seq.source, seq.id, methods, qf, options.describe,
                              phase(progress, seq.label + " describe queries"), &st);
    }
    std::vector<int> labels(seq.pairs.size());
    for (std::size_t k = 0; k < seq.pairs.size(); ++k) labels[k] = seq.pairs[k].label;
    std::vector<PrSeries> series;
    for (std::size_t m = 0; m < methods.size(); ++m) {
      CellResult& cell = res.cells[m][s];
      cell.describe = st.methods[m];
      if (query_only) {
        cell.describe.computed += st2.methods[m].computed;
        cell.describe.cached += st2.methods[m].cached;
        cell.describe.describe_seconds += st2.methods[m].describe_seconds;
      }
      const auto& db = query_only ? ddesc[m] : qdesc[m];
      cell.scores = score_pairs(*methods[m].method, qdesc[m], db, seq.pairs, options.describe.threads,
                                phase(progress, seq.label + " score " + methods[m].name));
      if (!res.perturbation.active()) cell.yaw_errors_deg = yaw_errors(*methods[m].method, qdesc[m], db, seq);
      cell.curve = precision_recall_curve(cell.scores, labels);
      cell.metrics = pair_metrics(cell.curve);
      if (!options.out_dir.empty()) {
        const auto dir = options.out_dir / "scores" / tag / methods[m].name;
        ensure_dir(dir);
        write_score_label(dir / (seq.label + ".txt"), cell.scores, labels);
        if (options.plots && plots_available()) {
          ensure_dir(options.out_dir / "plots");
          plot_loops(options.out_dir / "plots" / ("loops_" + tag + "_" + methods[m].name + "_" + seq.label + ".png"),
                     methods[m].name + " on " + seq.label + " (" + tag + "): loops at the F1max threshold",
                     seq.source->trajectory(), seq.pairs, cell.scores, cell.metrics.f1_threshold);
        }
      }
      series.push_back({methods[m].name + "  F1max " + f3(cell.metrics.f1_max) + "  EP " + f3(cell.metrics.ep),
                        cell.curve});
    }
    if (!options.out_dir.empty() && options.plots && plots_available()) {
      plot_pr_curves(options.out_dir / "plots" / ("pr_" + tag + "_" + seq.label + ".png"),
                     "Precision-recall on " + seq.label + " (" + tag + ")", series);
    }
  }
  return res;
}

std::string f1_ep_table(const PairEvalResult& r) {
  std::string out = "| Methods |";
  for (const auto& s : r.sequences) out += " " + s + " |";
  out += " Mean |\n|---|";
  for (std::size_t s = 0; s <= r.sequences.size(); ++s) out += "---|";
  out += "\n";
  for (std::size_t m = 0; m < r.methods.size(); ++m) {
    out += "| " + r.methods[m] + " |";
    double f = 0, e = 0;
    for (const auto& c : r.cells[m]) {
      out += " " + f3(c.metrics.f1_max) + "/" + f3(c.metrics.ep) + " |";
      f += c.metrics.f1_max;
      e += c.metrics.ep;
    }
    const double n = static_cast<double>(std::max<std::size_t>(1, r.cells[m].size()));
    out += " " + f3(f / n) + "/" + f3(e / n) + " |\n";
  }
  return out;
}

std::string f1_table(const std::vector<const PairEvalResult*>& results, const std::vector<std::string>& prefixes) {
  if (results.empty()) return {};
  std::string out = "| Methods |";
  std::size_t cols = 0;
  for (std::size_t i = 0; i < results.size(); ++i) {
    const std::string p = i < prefixes.size() ? prefixes[i] + " " : "";
    for (const auto& s : results[i]->sequences) out += " " + p + s + " |";
    out += " " + p + "Mean |";
    cols += results[i]->sequences.size() + 1;
  }
  out += "\n|---|";
  for (std::size_t c = 0; c < cols; ++c) out += "---|";
  out += "\n";
  for (std::size_t m = 0; m < results[0]->methods.size(); ++m) {
    out += "| " + results[0]->methods[m] + " |";
    for (const auto* r : results) {
      double f = 0;
      for (const auto& c : r->cells.at(m)) {
        out += " " + f3(c.metrics.f1_max) + " |";
        f += c.metrics.f1_max;
      }
      out += " " + f3(f / static_cast<double>(std::max<std::size_t>(1, r->cells[m].size()))) + " |";
    }
    out += "\n";
  }
  return out;
}

std::string pair_results_csv(const std::vector<const PairEvalResult*>& results) {
  std::string out =
      "perturbation,side,method,sequence,positives,negatives,f1max,threshold,precision_at_f1,recall_at_f1,ep,p_r0,"
      "r_p100,average_precision,auc,described,cached,describe_ms_per_frame\n";
  for (const auto* r : results) {
    for (std::size_t m = 0; m < r->methods.size(); ++m) {
      for (std::size_t s = 0; s < r->sequences.size(); ++s) {
        const auto& c = r->cells[m][s];
        const auto& x = c.metrics;
        out += r->perturbation.tag() + "," + to_string(r->side) + "," + r->methods[m] + "," + r->sequences[s] + "," +
               std::to_string(x.positives) + "," + std::to_string(x.negatives) + "," + g(x.f1_max, "%.6f") + "," +
               g(x.f1_threshold, "%.9g") + "," + g(x.f1_precision, "%.6f") + "," + g(x.f1_recall, "%.6f") + "," +
               g(x.ep, "%.6f") + "," + g(x.p_r0, "%.6f") + "," + g(x.r_p100, "%.6f") + "," +
               g(x.average_precision, "%.6f") + "," + g(x.auc_trapezoid, "%.6f") + "," +
               std::to_string(c.describe.computed) + "," + std::to_string(c.describe.cached) + "," +
               g(c.describe.ms_per_frame(), "%.3f") + "\n";
      }
    }
  }
  return out;
}

std::string timing_table(const std::vector<TimingResult>& rows) {
  std::string out =
      "| Methods | Size | KDTree/s | One Frame/ms | Total/s | Avg/s | Index (keys) | Describe ms/frame |\n"
      "|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    out += "| " + r.method + " | " + r.size + " | " + g(r.build_s, "%.4f") + " | " + g(r.one_frame_ms, "%.3f") +
           " | " + g(r.total_s, "%.4f") + " | " + g(r.avg_s, "%.5f") + " | " + r.index + " (" +
           std::to_string(r.database) + " x " + std::to_string(r.key_dim) + "-d) | " +
           (r.describe_ms > 0 ? g(r.describe_ms, "%.2f") : std::string("-")) + " |\n";
  }
  return out;
}

std::string timing_csv(const std::vector<TimingResult>& rows) {
  std::string out = "method,size,index,database,key_dim,build_s,one_frame_ms,total_s,avg_s,describe_ms\n";
  for (const auto& r : rows)
    out += r.method + "," + r.size + "," + r.index + "," + std::to_string(r.database) + "," +
           std::to_string(r.key_dim) + "," + g(r.build_s, "%.6f") + "," + g(r.one_frame_ms, "%.6f") + "," +
           g(r.total_s, "%.6f") + "," + g(r.avg_s, "%.6f") + "," + g(r.describe_ms, "%.4f") + "\n";
  return out;
}

std::string recall_table(const std::vector<RecallRow>& rows) {
  std::vector<std::string> cols, names;
  order(rows, [](const RecallRow& r) { return r.sequence; }, [](const RecallRow& r) { return r.method; }, cols, names);
  std::string out = "| Methods |";
  for (const auto& c : cols) out += " " + c + " |";
  out += " Mean |\n|---|";
  for (std::size_t c = 0; c <= cols.size(); ++c) out += "---|";
  out += "\n";
  for (const auto& n : names) {
    out += "| " + n + " |";
    double a = 0, b = 0, k = 0;
    for (const auto& c : cols) {
      auto it = std::find_if(rows.begin(), rows.end(), [&](const RecallRow& r) { return r.method == n && r.sequence == c; });
      if (it == rows.end()) {
        out += " - |";
        continue;
      }
      out += " " + f3(it->result.recall_at_1()) + "/" + f3(it->result.recall_at_percent()) + " |";
      a += it->result.recall_at_1();
      b += it->result.recall_at_percent();
      k += 1;
    }
    out += " " + f3(k > 0 ? a / k : 0) + "/" + f3(k > 0 ? b / k : 0) + " |\n";
  }
  return out;
}

std::string recall_csv(const std::vector<RecallRow>& rows) {
  std::string out = "method,sequence,queries,recall_at_1,k_percent,recall_at_percent\n";
  for (const auto& r : rows)
    out += r.method + "," + r.sequence + "," + std::to_string(r.result.queries) + "," +
           g(r.result.recall_at_1(), "%.6f") + "," + std::to_string(r.result.k_percent) + "," +
           g(r.result.recall_at_percent(), "%.6f") + "\n";
  return out;
}

}  // namespace dsc::eval
