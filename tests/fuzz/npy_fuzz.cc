// The .npy reader (results/npy.h ReadNpy). InputError naming the file, or a
// matrix that NpyBytes writes and ReadNpy reads back bit for bit. A header
// may not make the reader allocate more than the file holds.
#include <cstring>

#include "results/npy.h"
#include "tests/fuzz/fuzz_target.h"

NSFG_FUZZ_TARGET(npy) {
  using namespace nsfg;
  const std::string path =
      fuzz::WriteScratch("input.npy", {reinterpret_cast<const char*>(data), size});
  Eigen::MatrixXd m;
  if (!fuzz::ParseOrInputError(path, [&] { m = ReadNpy(path); })) return;
  if (static_cast<std::size_t>(m.size()) * sizeof(double) > size)
    fuzz::Fail("ReadNpy returned more numbers than the file holds");
  const std::string again = fuzz::WriteScratch("again.npy", NpyBytes(m));
  Eigen::MatrixXd back;
  try {
    back = ReadNpy(again);
  } catch (const std::exception& e) {
    fuzz::Fail("NpyBytes output does not read back", e.what());
  }
  if (back.rows() != m.rows() || back.cols() != m.cols() ||
      (m.size() > 0 && std::memcmp(back.data(), m.data(), sizeof(double) * m.size()) != 0))
    fuzz::Fail(".npy round trip is not bit for bit");
}
