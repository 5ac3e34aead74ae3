#include "results/npy.h"

#include <bit>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "problems/core.h"

namespace nsfg {

static_assert(std::endian::native == std::endian::little, "npy writer assumes little-endian");

std::string NpyBytes(const Eigen::MatrixXd& matrix) {
  std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': (" +
                       std::to_string(matrix.rows()) + ", " + std::to_string(matrix.cols()) +
                       "), }";
  // Magic (6) + version (2) + header length (2) + header, padded with
  // spaces to a multiple of 64 and ended by '\n'.
  const std::size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  const auto len = static_cast<std::uint16_t>(header.size());
  out += static_cast<char>(len & 0xff);
  out += static_cast<char>(len >> 8);
  out += header;
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major = matrix;
  out.append(reinterpret_cast<const char*>(row_major.data()),
             sizeof(double) * static_cast<std::size_t>(row_major.size()));
  return out;
}

Eigen::MatrixXd ReadNpy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the file");
  in.seekg(0, std::ios::end);
  const std::streamoff file_size = in.tellg();
  in.seekg(0, std::ios::beg);
  char magic[8];
  if (!in.read(magic, 8) || std::memcmp(magic, "\x93NUMPY", 6) != 0)
    throw InputError(path + ": not a .npy file");
  // Versions 1.0 (2-byte header length) and 2.0 / 3.0 (4 bytes).
  if (magic[6] < 1 || magic[6] > 3)
    throw InputError(path + ": unsupported .npy format version " +
                     std::to_string(static_cast<unsigned char>(magic[6])));
  std::size_t header_len = 0;
  if (magic[6] == 1) {
    unsigned char b[2];
    if (!in.read(reinterpret_cast<char*>(b), 2)) throw InputError(path + ": truncated .npy header");
    header_len = b[0] | (b[1] << 8);
  } else {
    unsigned char b[4];
    if (!in.read(reinterpret_cast<char*>(b), 4)) throw InputError(path + ": truncated .npy header");
    header_len = b[0] | (b[1] << 8) | (b[2] << 16) | (static_cast<std::size_t>(b[3]) << 24);
  }
  // Never allocate more than the file holds (a corrupt length or shape).
  const std::size_t prefix = magic[6] == 1 ? 10 : 12;
  if (static_cast<std::streamoff>(prefix + header_len) > file_size)
    throw InputError(path + ": truncated .npy header");
  std::string header(header_len, '\0');
  if (!in.read(header.data(), header_len)) throw InputError(path + ": truncated .npy header");
  if (header.find("'<f8'") == std::string::npos)
    throw InputError(path + ": only little-endian float64 (<f8) .npy files are supported");
  const bool fortran = header.find("'fortran_order': True") != std::string::npos;
  const std::size_t open = header.find('('),
                    close = header.find(')', open == std::string::npos ? 0 : open);
  if (open == std::string::npos || close == std::string::npos)
    throw InputError(path + ": .npy header has no shape");
  std::string shape = header.substr(open + 1, close - open - 1);
  for (char& c : shape)
    if (c == ',') c = ' ';
  std::istringstream s(shape);
  std::vector<long> dims;
  long d;
  while (s >> d) {
    if (d < 0) throw InputError(path + ": .npy shape has a negative dimension");
    dims.push_back(d);
  }
  if (!s.eof()) throw InputError(path + ": .npy shape is not a tuple of integers");
  if (dims.empty() || dims.size() > 2) throw InputError(path + ": .npy array must be 1-D or 2-D");
  const long rows = dims[0], cols = dims.size() == 2 ? dims[1] : 1;
  // Sizes are ints downstream (sample counts, dimensions); an empty array
  // with 10^12 rows would also take hours to copy element by element.
  constexpr long kMaxDimension = std::numeric_limits<int>::max();
  if (rows > kMaxDimension || cols > kMaxDimension)
    throw InputError(path + ": .npy shape has a dimension above " + std::to_string(kMaxDimension));
  const std::size_t available =
      static_cast<std::size_t>(file_size - static_cast<std::streamoff>(prefix + header_len)) /
      sizeof(double);
  if (cols != 0 && static_cast<std::size_t>(rows) > available / static_cast<std::size_t>(cols))
    throw InputError(path +
                     ": truncated .npy data (the shape needs more numbers than the file holds)");
  Eigen::MatrixXd m(rows, cols);
  std::vector<double> data(static_cast<std::size_t>(rows * cols));
  if (!in.read(reinterpret_cast<char*>(data.data()), sizeof(double) * data.size()))
    throw InputError(path + ": truncated .npy data");
  if (data.empty()) return m;
  for (long r = 0; r < rows; ++r)
    for (long c = 0; c < cols; ++c) m(r, c) = fortran ? data[c * rows + r] : data[r * cols + c];
  return m;
}

}  // namespace nsfg
