// A main() for the harnesses without libFuzzer (any compiler): runs LLVMFuzzerTestOneInput on
// every file named, or every file in every folder named. `make test` uses it to replay the seed
// corpus and every input a fuzzer ever found (fuzz/regressions/) through the normal build.
// Like libFuzzer's -malloc_limit_mb, it caps memory (here the address space, 1 GiB), so an input
// that makes a reader allocate what its header claims instead of what the data holds fails here
// too (std::bad_alloc is a finding).
#include <sys/resource.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "dsc/atomic_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  const rlimit limit{rlim_t{1} << 30, rlim_t{1} << 30};
  if (setrlimit(RLIMIT_AS, &limit) != 0) std::perror("setrlimit");
  namespace fs = std::filesystem;
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const fs::path p = argv[i];
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (e.is_regular_file()) inputs.push_back(e.path());
    } else {
      inputs.push_back(p);
    }
  }
  for (const auto& p : inputs) {
    const std::string bytes = dsc::read_file(p);
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::printf("replayed %zu inputs\n", inputs.size());
  return inputs.empty() ? 1 : 0;
}
