#pragma once
// Internal: the append-only storage of the database. A chunk holds `rows` entries (a multiple of
// 16) and is allocated whole, so nothing a reader may be looking at ever moves; the directory of
// chunks is copied on growth and the old copies are kept until the database dies.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "dsc/database.hpp"
#include "kernels.hpp"

namespace dsc::index_detail {

// Large arrays: 2 MiB-aligned and, on Linux, marked for transparent huge pages, so that filling a
// chunk costs a handful of page faults instead of one per 4 KiB (page faults dominated the build
// time on a VM). Contents are uninitialised.
void* alloc_big(std::size_t bytes);
struct FreeBig {
  void operator()(void* p) const noexcept;
};
template <class T>
using BigArray = std::unique_ptr<T[], FreeBig>;
template <class T>
BigArray<T> big_array(std::size_t n) {
  return BigArray<T>(static_cast<T*>(alloc_big(n * sizeof(T))));
}

// All arrays of a chunk live in one allocation (one arena: a few huge pages instead of thousands
// of small ones). Contents are uninitialised; add() writes every byte a reader may read.
struct Chunk {
  Chunk(std::size_t rows, std::size_t dim, std::size_t groups) : payload(rows) {
    std::size_t off = 0;
    auto take = [&](std::size_t n) {
      const std::size_t at = off;
      off += (n + 63) / 64 * 64;
      return at;
    };
    const std::size_t o_codes = take(rows / kBlockRows * groups * kGroupBytes);
    const std::size_t o_keys = take(rows * dim * sizeof(float));
    const std::size_t o_scale = take(rows * sizeof(float)), o_err = take(rows * sizeof(float));
    const std::size_t o_berr = take(rows / kBlockRows * sizeof(float)), o_norm2 = take(rows * sizeof(float));
    const std::size_t o_sum = take(rows * sizeof(std::int32_t)), o_time = take(rows * sizeof(double));
    const std::size_t o_frame = take(rows * sizeof(FrameId)), o_pose = take(rows * 12 * sizeof(double));
    const std::size_t o_has = take(rows);
    arena = big_array<unsigned char>(off);
    unsigned char* a = arena.get();
    codes = reinterpret_cast<std::int8_t*>(a + o_codes);
    keys = reinterpret_cast<float*>(a + o_keys);
    scale = reinterpret_cast<float*>(a + o_scale);
    err = reinterpret_cast<float*>(a + o_err);
    block_err = reinterpret_cast<float*>(a + o_berr);
    norm2 = reinterpret_cast<float*>(a + o_norm2);
    codesum = reinterpret_cast<std::int32_t*>(a + o_sum);
    time = reinterpret_cast<double*>(a + o_time);
    frame = reinterpret_cast<FrameId*>(a + o_frame);
    pose = reinterpret_cast<double*>(a + o_pose);
    has_pose = reinterpret_cast<bool*>(a + o_has);
    bytes = off + rows * sizeof(std::vector<float>);
  }

  BigArray<unsigned char> arena;
  std::int8_t* codes;       // blocked int8 codes (kernels.hpp)
  float* keys;              // rows x dim, row-major: exact distances, persistence
  float* scale;             // per row: quantisation step
  float* err;               // per row: |x - scale * code| (rounded up)
  float* block_err;         // per block of 16 rows: the largest err
  float* norm2;             // per row: scale^2 |code|^2
  std::int32_t* codesum;    // per row: 128 x sum of codes (VNNI offset)
  double* time;
  FrameId* frame;
  double* pose;             // per row: rows 0..2 of the 4x4 pose, row-major
  bool* has_pose;
  std::vector<std::vector<float>> payload;
  std::size_t bytes;        // allocated bytes (payload contents excluded)
};

struct Directory {
  std::vector<const Chunk*> chunks;
};

}  // namespace dsc::index_detail
