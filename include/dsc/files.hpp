#pragma once
// What the library checks about the files it reads and writes (docs/io.md, hardening).
//
// Inputs: only regular files are read. A directory, FIFO, device or socket is refused at once
// with a dsc::Error naming it (a FIFO is never waited on). read_file() (atomic_file.hpp) and
// every reader go through open_regular_file().
//
// Outputs (dsc::AtomicFile, atomic_file.hpp): a missing path or a regular file may be replaced.
// A directory, FIFO, device or socket is refused (`--out /dev/null` never replaces the device).
// A symbolic link is followed: the file it points to is replaced (in the target's folder) and
// the link stays. Temporary names "<name>.tmp.<pid>" fit the 255-byte name limit: a long
// name is shortened in the temporary's name, never in the output's.
//
// Interruption: every live temporary is listed in a process-wide table, and
// remove_temporaries() (async-signal-safe) unlinks them; the CLI calls it from its SIGINT /
// SIGTERM handler. The library installs no signal handler itself.
#include <cstdint>
#include <filesystem>

namespace dsc {

// open(2) of a regular file for reading (O_CLOEXEC), its size in *size; the caller closes the
// descriptor. Throws dsc::Error "<path>: no such file" / "is a directory, not a file" / "is a
// FIFO, not a regular file" / "is a device, not a regular file" / ...
int open_regular_file(const std::filesystem::path& path, std::uint64_t* size);

// For folder listings: throws the error open_regular_file would ("<path>: is a FIFO, not a
// regular file", a device, a socket) when `path` exists and is neither a regular file nor a
// directory. Only stat(2): nothing is opened. A missing path (a dangling link) passes.
void refuse_special_file(const std::filesystem::path& path);

// The checks AtomicFile(path) makes, without creating anything: throws dsc::Error naming path
// when it is not a regular file (nor a link to one, nor missing) or its folder does not exist.
// For commands that validate their outputs before expensive work.
void check_output(const std::filesystem::path& path);

// Unlinks the temporary of every live AtomicFile. Async-signal-safe (for signal handlers).
void remove_temporaries() noexcept;

}  // namespace dsc
