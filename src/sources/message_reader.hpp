#pragma once
// Bounds-checked reading of a serialised ROS message (ROS 1: packed little-endian; ROS 2: CDR,
// each primitive aligned to its size relative to the first byte after the 4-byte encapsulation
// header). Shared by the decoders of sensor_msgs/PointCloud2 and Livox CustomMsg.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "dsc/byte_order.hpp"
#include "dsc/error.hpp"

namespace dsc::sources::detail {

class MessageReader {
 public:
  // `type` names the message in errors ("truncated PointCloud2 message: ...").
  MessageReader(std::string_view bytes, const std::string& name, std::size_t pos, bool align, bool big,
                const char* type = "PointCloud2")
      : b_(bytes), name_(name), type_(type), base_(pos), pos_(pos), align_(align), big_(big) {}

  template <typename T>
  T get(const char* what) {
    if (align_) {
      const std::size_t rel = (pos_ - base_) % sizeof(T);
      if (rel) pos_ += sizeof(T) - rel;
    }
    need(sizeof(T), what);
    const T v = load_bytes<T>(reinterpret_cast<const unsigned char*>(b_.data()) + pos_, big_);
    pos_ += sizeof(T);
    return v;
  }
  std::string_view bytes(std::size_t n, const char* what) {
    need(n, what);
    const std::string_view v = b_.substr(pos_, n);
    pos_ += n;
    return v;
  }
  std::string string(const char* what) {
    const auto n = get<std::uint32_t>(what);
    std::string_view s = bytes(n, what);
    if (align_ && !s.empty() && s.back() == '\0') s.remove_suffix(1);  // CDR strings count their NUL
    return std::string(s);
  }
  void need(std::size_t n, const char* what) const {
    if (pos_ > b_.size() || b_.size() - pos_ < n)
      throw file_error(name_, std::string("truncated ") + type_ + " message: " + what + " needs " + std::to_string(n) +
                                  " bytes at offset " + std::to_string(pos_) + " of " + std::to_string(b_.size()));
  }
  // Bytes left after the read position.
  std::size_t left() const { return pos_ > b_.size() ? 0 : b_.size() - pos_; }
  bool aligned() const { return align_; }

 private:
  std::string_view b_;
  const std::string& name_;
  const char* type_;
  std::size_t base_, pos_;
  bool align_, big_;
};

// A reader of a ROS 1 message, and one of a CDR message after its encapsulation header (plain CDR,
// big or little endian; anything else is an error naming `name`).
inline MessageReader ros1_reader(std::string_view bytes, const std::string& name, const char* type) {
  return MessageReader(bytes, name, 0, false, false, type);
}
inline MessageReader cdr_reader(std::string_view bytes, const std::string& name, const char* type) {
  if (bytes.size() < 4) throw file_error(name, "truncated CDR message: no encapsulation header");
  const auto kind = static_cast<unsigned char>(bytes[1]);
  if (bytes[0] != 0 || kind > 1)
    throw file_error(name, "CDR encapsulation " + std::to_string(static_cast<unsigned char>(bytes[0])) + "," +
                               std::to_string(kind) + " is not plain CDR (big or little endian)");
  return MessageReader(bytes, name, 4, true, kind == 0, type);
}

}  // namespace dsc::sources::detail
