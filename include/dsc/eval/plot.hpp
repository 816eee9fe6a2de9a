#pragma once
// PNG plots of an evaluation (cairo), written atomically:
//  * the precision-recall curves of several methods on one sequence;
//  * the trajectory (camera x-z plane) with the loops detected at a threshold: true positives
//    (green, at the query position), false positives (red, a line between the two frames),
//    missed positives (orange);
//  * trajectories (top view, x-y of the world frame) with loop closures drawn between frames.
#include <cstddef>
#include <filesystem>
#include <utility>
#include <string>
#include <vector>

#include "dsc/eval/ground_truth.hpp"
#include "dsc/eval/metrics.hpp"
#include "dsc/trajectory.hpp"

#include <Eigen/Core>

namespace dsc::eval {

// False in a build without cairo (DSC_BUILD_PLOTS=OFF): the plot functions then throw
// dsc::Error, and the evaluation writes no PNGs.
bool plots_available();

struct PlotConfig {
  int width = 800;    // pixels
  int height = 800;
  int margin = 60;    // pixels around the plot area (axes labels live here)
};

struct PrSeries {
  std::string label;  // legend text, e.g. "sc (F1 0.750)"
  PrCurve curve;
};

void plot_pr_curves(const std::filesystem::path& png, const std::string& title,
                    const std::vector<PrSeries>& series, const PlotConfig& config = {});

struct LoopCounts {
  std::size_t true_positives = 0, false_positives = 0, missed = 0;
};

// A pair is detected when its score >= threshold. Returns what was drawn.
LoopCounts plot_loops(const std::filesystem::path& png, const std::string& title, const Trajectory& trajectory,
                      const std::vector<Pair>& pairs, const std::vector<double>& scores, double threshold,
                      const PlotConfig& config = {});

struct TrajectoryLine {
  std::string label;               // legend text
  std::vector<Eigen::Vector2d> xy;  // positions, metres
};

// Draws every line (palette colours, equal axis scales) and, on line `loops_on`, each loop
// (first, second frame index) as a thin segment between its two positions.
void plot_trajectories(const std::filesystem::path& png, const std::string& title,
                       const std::vector<TrajectoryLine>& lines,
                       const std::vector<std::pair<std::size_t, std::size_t>>& loops, std::size_t loops_on,
                       const PlotConfig& config = {});

}  // namespace dsc::eval
