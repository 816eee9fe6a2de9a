#pragma once
// Internal: the append-only storage of the database. A chunk holds `rows` entries (a multiple of
// 16) and is allocated whole, so nothing a reader may be looking at ever moves; the directory of
// chunks is copied on growth and the old copies are kept until the database dies.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "dsc/database.hpp"
#include "kernels.hpp"

namespace dsc::index_detail {

struct Chunk {
  Chunk(std::size_t rows, std::size_t dim, std::size_t groups)
      : keys(rows * dim),
        codes(rows / kBlockRows * groups * kGroupBytes, 0),
        scale(rows),
        err(rows),
        norm2(rows),
        codesum(rows),
        time(rows),
        frame(rows),
        pose(rows),
        payload(rows) {}

  std::vector<float> keys;          // rows x dim, row-major: exact distances, persistence
  std::vector<std::int8_t> codes;   // blocked int8 codes (kernels.hpp)
  std::vector<float> scale;         // per row: quantisation step
  std::vector<float> err;           // per row: |x - scale * code| (rounded up)
  std::vector<float> norm2;         // per row: scale^2 |code|^2
  std::vector<std::int32_t> codesum;  // per row: 128 x sum of codes (VNNI offset)
  std::vector<double> time;
  std::vector<FrameId> frame;
  std::vector<std::optional<Eigen::Matrix4d>> pose;
  std::vector<std::vector<float>> payload;
};

struct Directory {
  std::vector<const Chunk*> chunks;
};

}  // namespace dsc::index_detail
