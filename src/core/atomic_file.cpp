#include "dsc/atomic_file.hpp"

#include <unistd.h>

#include <sstream>
#include <system_error>

#include "dsc/error.hpp"

namespace dsc {

AtomicFile::AtomicFile(const std::filesystem::path& path) : path_(path) {
  tmp_ = path_;
  tmp_ += ".tmp." + std::to_string(::getpid());
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_) throw file_error(path_.string(), "cannot open for writing");
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
}

void AtomicFile::write(const void* data, std::size_t bytes) {
  out_.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
  if (!out_) throw file_error(path_.string(), "write failed");
}

void AtomicFile::commit() {
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || out_.fail()) throw file_error(path_.string(), "write failed (disk full?)");
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) throw file_error(path_.string(), "cannot rename temporary file: " + ec.message());
  committed_ = true;
}

void write_file_atomic(const std::filesystem::path& path, const std::string& bytes) {
  AtomicFile f(path);
  f.write(bytes.data(), bytes.size());
  f.commit();
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw file_error(path.string(), std::filesystem::exists(path) ? "cannot open" : "no such file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw file_error(path.string(), "read failed");
  return ss.str();
}

}  // namespace dsc
