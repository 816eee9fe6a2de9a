// The plots in a build without cairo (DSC_BUILD_PLOTS=OFF): plots_available() is false, and the
// evaluation skips its PNGs; calling a plot function anyway says why nothing is drawn.
#include "dsc/error.hpp"
#include "dsc/eval/plot.hpp"

namespace dsc::eval {

bool plots_available() { return false; }

void plot_pr_curves(const std::filesystem::path& png, const std::string&, const std::vector<PrSeries>&,
                    const PlotConfig&) {
  throw file_error(png.string(), "PNG plots are not in this build (DSC_BUILD_PLOTS=OFF)");
}

LoopCounts plot_loops(const std::filesystem::path& png, const std::string&, const Trajectory&,
                      const std::vector<Pair>&, const std::vector<double>&, double, const PlotConfig&) {
  throw file_error(png.string(), "PNG plots are not in this build (DSC_BUILD_PLOTS=OFF)");
}

void plot_trajectories(const std::filesystem::path& png, const std::string&, const std::vector<TrajectoryLine>&,
                       const std::vector<std::pair<std::size_t, std::size_t>>&, std::size_t, const PlotConfig&) {
  throw file_error(png.string(), "PNG plots are not in this build (DSC_BUILD_PLOTS=OFF)");
}

}  // namespace dsc::eval
