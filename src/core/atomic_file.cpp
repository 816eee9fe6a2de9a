#include "dsc/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <system_error>

#include "dsc/error.hpp"
#include "dsc/files.hpp"

namespace dsc {

namespace {

namespace fs = std::filesystem;

// Live temporaries, for remove_temporaries(). Fixed size and lock-free so that a signal handler
// may read it; a process with more live outputs than slots just leaves the extra ones out.
constexpr int kSlots = 64;
std::array<std::atomic<const char*>, kSlots> g_live{};

void register_temporary(const char* name) {
  for (auto& slot : g_live) {
    const char* expected = nullptr;
    if (slot.compare_exchange_strong(expected, name)) return;
  }
}

void unregister_temporary(const char* name) {
  for (auto& slot : g_live) {
    const char* expected = name;
    if (slot.compare_exchange_strong(expected, nullptr)) return;
  }
}

// NAME_MAX of Linux file systems (ext4, xfs, btrfs, tmpfs).
constexpr std::size_t kNameMax = 255;

std::string describe_type(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISCHR(m) || S_ISBLK(m)) return "a device";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

// The file to replace: `path`, or the final target of a symlink at `path`; refuses anything
// that exists and is not a regular file.
fs::path output_target(const fs::path& path) {
  fs::path target = path;
  for (int hops = 0;; ++hops) {
    struct stat st {};
    if (::lstat(target.c_str(), &st) != 0) {
      if (errno == ENOENT) return target;  // a new file (a dangling link: created where it points)
      throw file_error(path.string(), std::string("cannot write: ") + std::strerror(errno));
    }
    if (S_ISREG(st.st_mode)) return target;
    if (!S_ISLNK(st.st_mode)) {
      throw file_error(path.string(), "is " + describe_type(st.st_mode) + ", not a regular file; refusing to replace it");
    }
    if (hops >= 40) throw file_error(path.string(), "too many levels of symbolic links");
    std::error_code ec;
    const fs::path link = fs::read_symlink(target, ec);
    if (ec) throw file_error(path.string(), "cannot read symbolic link: " + ec.message());
    target = link.is_absolute() ? link : target.parent_path() / link;
  }
}

fs::path temporary_name(const fs::path& target) {
  const std::string suffix = ".tmp." + std::to_string(::getpid());
  std::string name = target.filename().string();
  if (name.size() + suffix.size() > kNameMax) name.resize(kNameMax - suffix.size());
  return target.parent_path() / (name + suffix);
}

}  // namespace

// path_ is the file to replace: the given path, or the file a symbolic link there points to.
AtomicFile::AtomicFile(const fs::path& path) : path_(output_target(path)) {
  tmp_ = temporary_name(path_);
  register_temporary(tmp_.c_str());  // tmp_ is not modified again: its c_str() stays valid
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_) {
    unregister_temporary(tmp_.c_str());
    throw file_error(path.string(), "cannot open for writing");
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    fs::remove(tmp_, ec);
    unregister_temporary(tmp_.c_str());
  }
}

void AtomicFile::write(const void* data, std::size_t bytes) {
  if (bytes == 0) return;
  out_.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
  if (!out_) throw file_error(path_.string(), "write failed");
}

void AtomicFile::commit() {
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || out_.fail()) throw file_error(path_.string(), "write failed (disk full?)");
  std::error_code ec;
  fs::rename(tmp_, path_, ec);
  if (ec) throw file_error(path_.string(), "cannot rename temporary file: " + ec.message());
  committed_ = true;
  unregister_temporary(tmp_.c_str());
}

void check_output(const fs::path& path) {
  const fs::path target = output_target(path);
  const fs::path folder = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw file_error(path.string(), "cannot write: folder " + folder.string() + " does not exist");
}

void write_file_atomic(const fs::path& path, const std::string& bytes) {
  AtomicFile f(path);
  f.write(bytes.data(), bytes.size());
  f.commit();
}

int open_regular_file(const fs::path& path, std::uint64_t* size) {
  // O_NONBLOCK: a FIFO is refused below instead of waiting for a writer; cleared after.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) {
    const int e = errno;
    throw file_error(path.string(), e == ENOENT ? std::string("no such file") : std::string("cannot open: ") + std::strerror(e));
  }
  struct stat st {};
  std::string problem;
  if (::fstat(fd, &st) != 0) problem = std::string("cannot stat: ") + std::strerror(errno);
  else if (S_ISDIR(st.st_mode)) problem = "is a directory, not a file";
  else if (!S_ISREG(st.st_mode)) problem = "is " + describe_type(st.st_mode) + ", not a regular file";
  if (!problem.empty()) {
    ::close(fd);
    throw file_error(path.string(), problem);
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  *size = static_cast<std::uint64_t>(st.st_size);
  return fd;
}

void refuse_special_file(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || S_ISREG(st.st_mode) || S_ISDIR(st.st_mode)) return;
  throw file_error(path.string(), "is " + describe_type(st.st_mode) + ", not a regular file");
}

std::string read_file(const fs::path& path) {
  std::uint64_t size = 0;
  const int fd = open_regular_file(path, &size);
  std::string bytes;
  std::string problem;
  try {
    bytes.resize(static_cast<std::size_t>(size));
  } catch (const std::bad_alloc&) {
    ::close(fd);
    throw file_error(path.string(), "too large to read (" + std::to_string(size) + " bytes)");
  }
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd, bytes.data() + done, std::min<std::size_t>(bytes.size() - done, std::size_t{1} << 30));
    if (n < 0) {
      if (errno == EINTR) continue;
      problem = std::string("read failed: ") + std::strerror(errno);
      break;
    }
    if (n == 0) {
      problem = "file shrank while being read";
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (!problem.empty()) throw file_error(path.string(), problem);
  return bytes;
}

void remove_temporaries() noexcept {
  for (auto& slot : g_live) {
    const char* name = slot.load();
    if (name) ::unlink(name);
  }
}

}  // namespace dsc
