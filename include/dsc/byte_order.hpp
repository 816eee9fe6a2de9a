#pragma once
// Reading a value of type T from unaligned bytes, byte-swapped when the data's endianness is not
// the host's (the binary readers assume a little-endian host: static_assert in dsc_io), and
// appending one as the host lays it out (the writers of dsc's own little-endian files).
#include <algorithm>
#include <cstring>
#include <string>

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

template <typename T>
void append_bytes(std::string& out, const T& v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

}  // namespace dsc
