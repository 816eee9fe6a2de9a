#pragma once
// FNV-1a, 64 bit: the one byte hash behind the project's file checksums and cache ids, and
// hex16, the way those ids are written.
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace dsc {

// The standard 64-bit FNV offset basis.
inline constexpr std::uint64_t kFnv1aBasis = 0xcbf29ce484222325ull;
// The basis the model file (format v1) and the training feature cache (DSCFEAT1) were written
// with: the standard basis with its last decimal digit lost (14695981039346656037 ->
// 1469598103934665603). Still a fine hash; kept so that every existing file verifies.
inline constexpr std::uint64_t kFnv1aBasisFileV1 = 1469598103934665603ull;

// One signature only (bytes as a string_view), so that fnv1a("ab", h) cannot be read as a
// pointer and a length.
inline std::uint64_t fnv1a(std::string_view bytes, std::uint64_t h = kFnv1aBasis) noexcept {
  for (const char c : bytes) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ull;
  return h;
}

// A 64-bit hash as 16 lower-case hex digits (cache ids and fingerprints).
inline std::string hex16(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace dsc
