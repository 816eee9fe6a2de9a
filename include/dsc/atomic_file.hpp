#pragma once
// Write-to-temporary-then-rename, so that a failure never leaves a partial output file.
//
//   dsc::AtomicFile out(path);          // opens "<path>.tmp.<pid>" for binary writing
//   out.stream() << ...;
//   out.commit();                       // flush, check, rename onto path
//   // destructor without commit(): the temporary is removed, path is untouched
#include <filesystem>
#include <fstream>
#include <string>

namespace dsc {

class AtomicFile {
 public:
  explicit AtomicFile(const std::filesystem::path& path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ofstream& stream() { return out_; }
  void write(const void* data, std::size_t bytes);
  void commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

// Whole-file helpers.
void write_file_atomic(const std::filesystem::path& path, const std::string& bytes);
std::string read_file(const std::filesystem::path& path);  // throws dsc::Error if unreadable

}  // namespace dsc
