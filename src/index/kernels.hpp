#pragma once
// Internal: the int8 dot-product kernels of the database's bound pass.
//
// Code layout: rows are grouped in blocks of 16; a block holds `groups` groups of 64 bytes, group g
// being 16 rows x 4 consecutive dimensions (bytes 4g..4g+3 of row r at offset 64g + 4r). One
// 512-bit VNNI instruction (vpdpbusd) multiplies a whole group with the broadcast query bytes and
// accumulates one int32 per row: no horizontal sums.
#include <cstddef>
#include <cstdint>
#include <string>

namespace dsc::index_detail {

constexpr std::size_t kBlockRows = 16;
constexpr std::size_t kGroupDims = 4;
constexpr std::size_t kGroupBytes = kBlockRows * kGroupDims;  // 64

// The query in the two forms the kernels want: signed codes in [-127, 127] and the same plus 128
// as unsigned bytes (VNNI multiplies unsigned by signed bytes).
struct QueryBytes {
  const std::int8_t* s8 = nullptr;   // groups * 4
  const std::uint8_t* u8 = nullptr;  // groups * 4
};

// out[16 b + r] = sum_j q[j] * code(b, r, j) for every row r of blocks [0, nblocks); `codesum`
// (16 per block) holds 128 x each row's sum of codes (the VNNI kernel removes its +128 offset).
using DotKernel = void (*)(const std::int8_t* blocks, std::size_t nblocks, std::size_t groups,
                           QueryBytes q, const std::int32_t* codesum, std::int32_t* out);

void dot_portable(const std::int8_t* blocks, std::size_t nblocks, std::size_t groups, QueryBytes q,
                  const std::int32_t* codesum, std::int32_t* out);
void dot_avx2(const std::int8_t* blocks, std::size_t nblocks, std::size_t groups, QueryBytes q,
              const std::int32_t* codesum, std::int32_t* out);
void dot_avx512_vnni(const std::int8_t* blocks, std::size_t nblocks, std::size_t groups,
                     QueryBytes q, const std::int32_t* codesum, std::int32_t* out);

struct Quantised;
// Quantises dim floats to int8 codes; returns scale, rigorous error bound, |x^|^2, code sum.
using QuantiseFn = Quantised (*)(const float* x, std::size_t dim, std::int8_t* codes);
// d2m[j] = lower float estimate of |q^ - x^|^2 for `rows` rows (see bounds.hpp).
using BoundFn = void (*)(const std::int32_t* dots, const float* scale, const float* norm2, float A,
                         float B, std::size_t rows, float* d2m);

// One instruction set's kernels.
struct Kernels {
  DotKernel dot;
  QuantiseFn quantise;
  BoundFn bound;
  const char* name;  // "avx512-vnni", "avx2", "portable"
};
Kernels portable_kernels();
Kernels avx2_kernels();         // only where cpu_has_avx2()
Kernels avx512_vnni_kernels();  // only where cpu_has_avx512_vnni()

bool cpu_has_avx2();
bool cpu_has_avx512_vnni();

}  // namespace dsc::index_detail
