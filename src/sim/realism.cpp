#include "dsc/sim/realism.hpp"

#include <cstdio>

#include "dsc/io.hpp"

namespace dsc::sim {

std::vector<std::size_t> kitti00_real_frames() { return {0, 1, 2, 3, 4, 5, 15, 94, 95, 198, 199}; }

std::vector<RealismRow> realism_check(const SimulatedSequence& seq, const std::filesystem::path& sequence_dir,
                                      const std::vector<std::size_t>& frames) {
  std::vector<RealismRow> rows;
  const SensorConfig& sensor = seq.raycaster().sensor();
  for (std::size_t f : frames) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06zu.bin", f);
    RealismRow row;
    row.frame = f;
    row.real = scan_stats(io::read_kitti_bin(sequence_dir / "velodyne" / name), sensor);
    row.sim = scan_stats(seq.frame(f), sensor);
    row.range_intersection = histogram_intersection(row.real.range_share, row.sim.range_share);
    row.beam_intersection = histogram_intersection(row.real.per_beam, row.sim.per_beam);
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace dsc::sim
