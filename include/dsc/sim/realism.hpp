#pragma once
// The realism check: simulate a real KITTI sequence's frames at their own ground-truth poses and
// compare with the real scans (point count, per-beam counts, range histogram, ground share).
#include <cstdint>
#include <filesystem>
#include <vector>

#include "dsc/sim/scan_stats.hpp"
#include "dsc/sim/simulated_sequence.hpp"

namespace dsc::sim {

struct RealismRow {
  std::size_t frame = 0;
  ScanStats real, sim;
  double range_intersection = 0.0;  // histogram_intersection of the range shares
  double beam_intersection = 0.0;   // ... of the per-beam counts
};

// The frames of KITTI 00 that exist as real scans in the shared data.
std::vector<std::size_t> kitti00_real_frames();

// For each frame f: the real scan DIR/velodyne/%06d.bin next to seq.frame(f). seq must be built
// from DIR's trajectory.
std::vector<RealismRow> realism_check(const SimulatedSequence& seq, const std::filesystem::path& sequence_dir,
                                      const std::vector<std::size_t>& frames);

}  // namespace dsc::sim
