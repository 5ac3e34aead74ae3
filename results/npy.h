// NumPy .npy files (format version 1.0, little-endian float64, C order), so
// that samples load with numpy.load in one line.
#pragma once

#include <Eigen/Core>
#include <string>

namespace nsfg {

// The bytes of a .npy file holding `matrix` (rows x cols).
std::string NpyBytes(const Eigen::MatrixXd& matrix);
// Reads a 2-D (or 1-D, as one column) float64 .npy file; throws InputError
// naming the file for anything else.
Eigen::MatrixXd ReadNpy(const std::string& path);

}  // namespace nsfg
