// The int8 dot-product kernels. Each SIMD kernel is compiled for its instruction set with a
// function attribute and chosen at run time (cpu_has_*), so the library runs on any x86-64 and
// needs no -march flag.
#include "kernels.hpp"

#include "bounds.hpp"

#include <cstring>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define DSC_X86 1
#endif

namespace dsc::index_detail {

namespace {
Quantised quantise_portable(const float* x, std::size_t dim, std::int8_t* codes) {
  return quantise_body(x, dim, codes);
}
void bound_portable(const std::int32_t* dots, const float* scale, const float* norm2, float A, float B,
                    std::size_t rows, float* d2m) {
  bound_body(dots, scale, norm2, A, B, rows, d2m);
}
}  // namespace

Kernels portable_kernels() { return {dot_portable, quantise_portable, bound_portable, "portable"}; }

void dot_portable(const std::int8_t* blocks, std::size_t nblocks, std::size_t groups, QueryBytes q,
                  const std::int32_t* /*codesum*/, std::int32_t* out) {
  for (std::size_t b = 0; b < nblocks; ++b) {
    const std::int8_t* blk = blocks + b * groups * kGroupBytes;
    std::int32_t acc[kBlockRows] = {};
    for (std::size_t g = 0; g < groups; ++g) {
      const std::int8_t* p = blk + g * kGroupBytes;
      const std::int32_t q0 = q.s8[4 * g], q1 = q.s8[4 * g + 1], q2 = q.s8[4 * g + 2],
                         q3 = q.s8[4 * g + 3];
      for (std::size_t r = 0; r < kBlockRows; ++r) {
        acc[r] += q0 * p[4 * r] + q1 * p[4 * r + 1] + q2 * p[4 * r + 2] + q3 * p[4 * r + 3];
      }
    }
    std::memcpy(out + b * kBlockRows, acc, sizeof acc);
  }
}

#ifdef DSC_X86

bool cpu_has_avx2() { return __builtin_cpu_supports("avx2"); }
bool cpu_has_avx512_vnni() {
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512vnni");
}

// Signed x signed bytes without VNNI: |q| (unsigned) times x carrying q's sign; pairs of
// products are at most 2 * 127 * 127 = 32258, so vpmaddubsw never saturates (codes are in
// [-127, 127], never -128).
__attribute__((target("avx2"))) void dot_avx2(const std::int8_t* blocks, std::size_t nblocks,
                                              std::size_t groups, QueryBytes q,
                                              const std::int32_t* /*codesum*/, std::int32_t* out) {
  const __m256i ones = _mm256_set1_epi16(1);
  for (std::size_t b = 0; b < nblocks; ++b) {
    const std::int8_t* blk = blocks + b * groups * kGroupBytes;
    __m256i lo = _mm256_setzero_si256(), hi = _mm256_setzero_si256();
    for (std::size_t g = 0; g < groups; ++g) {
      std::int32_t qq;
      std::memcpy(&qq, q.s8 + 4 * g, 4);
      const __m256i qb = _mm256_set1_epi32(qq);
      const __m256i qa = _mm256_abs_epi8(qb);
      const auto* p = reinterpret_cast<const __m256i*>(blk + g * kGroupBytes);
      const __m256i x0 = _mm256_sign_epi8(_mm256_loadu_si256(p), qb);
      const __m256i x1 = _mm256_sign_epi8(_mm256_loadu_si256(p + 1), qb);
      lo = _mm256_add_epi32(lo, _mm256_madd_epi16(_mm256_maddubs_epi16(qa, x0), ones));
      hi = _mm256_add_epi32(hi, _mm256_madd_epi16(_mm256_maddubs_epi16(qa, x1), ones));
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + b * kBlockRows), lo);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + b * kBlockRows + 8), hi);
  }
}

// vpdpbusd: (q + 128) as unsigned bytes times signed codes, 4 products summed into each row's
// int32 lane; the offset (128 * sum of the row's codes, `codesum`) is removed at the end. Four accumulators hide latency.
__attribute__((target("avx512f,avx512bw,avx512vnni"))) void dot_avx512_vnni(
    const std::int8_t* blocks, std::size_t nblocks, std::size_t groups, QueryBytes q,
    const std::int32_t* codesum, std::int32_t* out) {
  const std::size_t g4 = groups / 4 * 4;
  const std::size_t stride = groups * kGroupBytes;
  std::size_t b = 0;
  // Two blocks at a time: each broadcast of query bytes feeds two multiplies.
  for (; b + 2 <= nblocks; b += 2) {
    const std::int8_t* p0 = blocks + b * stride;
    const std::int8_t* p1 = p0 + stride;
    __m512i a0 = _mm512_setzero_si512(), a1 = _mm512_setzero_si512();
    __m512i c0 = _mm512_setzero_si512(), c1 = _mm512_setzero_si512();
    std::size_t g = 0;
    for (; g + 2 <= groups; g += 2) {
      std::int32_t qq[2];
      std::memcpy(qq, q.u8 + 4 * g, 8);
      const __m512i q0 = _mm512_set1_epi32(qq[0]), q1 = _mm512_set1_epi32(qq[1]);
      a0 = _mm512_dpbusd_epi32(a0, q0, _mm512_loadu_si512(p0 + g * kGroupBytes));
      c0 = _mm512_dpbusd_epi32(c0, q0, _mm512_loadu_si512(p1 + g * kGroupBytes));
      a1 = _mm512_dpbusd_epi32(a1, q1, _mm512_loadu_si512(p0 + (g + 1) * kGroupBytes));
      c1 = _mm512_dpbusd_epi32(c1, q1, _mm512_loadu_si512(p1 + (g + 1) * kGroupBytes));
    }
    for (; g < groups; ++g) {
      std::int32_t qq;
      std::memcpy(&qq, q.u8 + 4 * g, 4);
      const __m512i q0 = _mm512_set1_epi32(qq);
      a0 = _mm512_dpbusd_epi32(a0, q0, _mm512_loadu_si512(p0 + g * kGroupBytes));
      c0 = _mm512_dpbusd_epi32(c0, q0, _mm512_loadu_si512(p1 + g * kGroupBytes));
    }
    const __m512i r0 = _mm512_sub_epi32(_mm512_add_epi32(a0, a1), _mm512_loadu_si512(codesum + b * kBlockRows));
    const __m512i r1 =
        _mm512_sub_epi32(_mm512_add_epi32(c0, c1), _mm512_loadu_si512(codesum + (b + 1) * kBlockRows));
    _mm512_storeu_si512(out + b * kBlockRows, r0);
    _mm512_storeu_si512(out + (b + 1) * kBlockRows, r1);
  }
  for (; b < nblocks; ++b) {
    const std::int8_t* blk = blocks + b * stride;
    __m512i a0 = _mm512_setzero_si512(), a1 = _mm512_setzero_si512();
    __m512i a2 = _mm512_setzero_si512(), a3 = _mm512_setzero_si512();
    std::size_t g = 0;
    for (; g < g4; g += 4) {
      std::int32_t qq[4];
      std::memcpy(qq, q.u8 + 4 * g, 16);
      const std::int8_t* p = blk + g * kGroupBytes;
      a0 = _mm512_dpbusd_epi32(a0, _mm512_set1_epi32(qq[0]), _mm512_loadu_si512(p));
      a1 = _mm512_dpbusd_epi32(a1, _mm512_set1_epi32(qq[1]), _mm512_loadu_si512(p + 64));
      a2 = _mm512_dpbusd_epi32(a2, _mm512_set1_epi32(qq[2]), _mm512_loadu_si512(p + 128));
      a3 = _mm512_dpbusd_epi32(a3, _mm512_set1_epi32(qq[3]), _mm512_loadu_si512(p + 192));
    }
    for (; g < groups; ++g) {
      std::int32_t qq;
      std::memcpy(&qq, q.u8 + 4 * g, 4);
      a0 = _mm512_dpbusd_epi32(a0, _mm512_set1_epi32(qq), _mm512_loadu_si512(blk + g * kGroupBytes));
    }
    __m512i acc = _mm512_add_epi32(_mm512_add_epi32(a0, a1), _mm512_add_epi32(a2, a3));
    acc = _mm512_sub_epi32(acc, _mm512_loadu_si512(codesum + b * kBlockRows));
    _mm512_storeu_si512(out + b * kBlockRows, acc);
  }
}

namespace {
__attribute__((target("avx2"))) Quantised quantise_avx2(const float* x, std::size_t dim, std::int8_t* codes) {
  return quantise_body(x, dim, codes);
}
__attribute__((target("avx2"))) void bound_avx2(const std::int32_t* dots, const float* scale,
                                                const float* norm2, float A, float B, std::size_t rows,
                                                float* d2m) {
  bound_body(dots, scale, norm2, A, B, rows, d2m);
}
__attribute__((target("avx512f,avx512bw"))) Quantised quantise_avx512(const float* x, std::size_t dim,
                                                                      std::int8_t* codes) {
  return quantise_body(x, dim, codes);
}
__attribute__((target("avx512f,avx512bw"))) void bound_avx512(const std::int32_t* dots, const float* scale,
                                                              const float* norm2, float A, float B,
                                                              std::size_t rows, float* d2m) {
  bound_body(dots, scale, norm2, A, B, rows, d2m);
}
}  // namespace

Kernels avx2_kernels() { return {dot_avx2, quantise_avx2, bound_avx2, "avx2"}; }
Kernels avx512_vnni_kernels() { return {dot_avx512_vnni, quantise_avx512, bound_avx512, "avx512-vnni"}; }

#else

Kernels avx2_kernels() { return portable_kernels(); }
Kernels avx512_vnni_kernels() { return portable_kernels(); }
bool cpu_has_avx2() { return false; }
bool cpu_has_avx512_vnni() { return false; }
void dot_avx2(const std::int8_t* blocks, std::size_t nblocks, std::size_t groups, QueryBytes q,
              const std::int32_t* codesum, std::int32_t* out) {
  dot_portable(blocks, nblocks, groups, q, codesum, out);
}
void dot_avx512_vnni(const std::int8_t* blocks, std::size_t nblocks, std::size_t groups,
                     QueryBytes q, const std::int32_t* codesum, std::int32_t* out) {
  dot_portable(blocks, nblocks, groups, q, codesum, out);
}

#endif

}  // namespace dsc::index_detail
