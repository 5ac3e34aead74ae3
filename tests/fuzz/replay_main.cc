// The regression test of the fuzz targets: `nsfg_fuzz_replay TARGET PATH...`
// runs the target's body (tests/fuzz/fuzz_target.h) on every file, and on
// every file of every folder, given. A finding aborts (non-zero exit, the
// file named on stderr just before); success prints the number of inputs.
// Built in every configuration, so the committed crash inputs
// (tests/fuzz/regressions/<target>/) are replayed by plain ctest too.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <vector>

#include "tests/fuzz/fuzz_target.h"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  if (argc < 3) {
    std::cerr << "usage: nsfg_fuzz_replay TARGET FILE_OR_DIR...\n";
    return 2;
  }
  const nsfg::fuzz::Body body = nsfg::fuzz::Find(argv[1]);
  if (!body) {
    std::cerr << "nsfg_fuzz_replay: unknown target " << argv[1] << "\n";
    return 2;
  }
  std::vector<fs::path> files;
  for (int i = 2; i < argc; ++i) {
    const fs::path p(argv[i]);
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (e.is_regular_file()) files.push_back(e.path());
    } else if (fs::is_regular_file(p)) {
      files.push_back(p);
    } else {
      std::cerr << "nsfg_fuzz_replay: no such file or folder " << p << "\n";
      return 2;
    }
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::cerr << "replay " << argv[1] << " " << f.string() << "\n";
    body(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::cout << argv[1] << ": " << files.size() << " inputs replayed, no finding\n";
  return 0;
}
