#pragma once
// Helpers of the io tests: write raw bytes, expect a dsc::Error whose message names the file.
#include <filesystem>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"

namespace dsc::test {

inline void write_bytes(const std::filesystem::path& path, const void* data, std::size_t bytes) {
  write_file_atomic(path, std::string(static_cast<const char*>(data), bytes));
}

// Runs fn, expects a dsc::Error (BadInput) whose message contains the file name and `what`.
inline void expect_file_error(const std::function<void()>& fn, const std::filesystem::path& file,
                              const std::string& what) {
  try {
    fn();
    ADD_FAILURE() << "no dsc::Error thrown for " << file;
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file.filename().string()), std::string::npos) << "message does not name the file: " << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << "message lacks '" << what << "': " << msg;
    EXPECT_EQ(e.kind(), Error::Kind::BadInput) << msg;
  }
}

}  // namespace dsc::test
