#pragma once
// Reading a value of type T from unaligned bytes, byte-swapped when the data's endianness is not
// the host's (the binary readers assume a little-endian host: static_assert in dsc_io).
#include <algorithm>
#include <cstring>

namespace dsc {

template <typename T>
T load_bytes(const unsigned char* p, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

}  // namespace dsc
