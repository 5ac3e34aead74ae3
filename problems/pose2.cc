// Pose2 is header-only (templated on the scalar); this file instantiates the
// double version once so that errors in the template show up in the library.
#include "problems/pose2.h"

namespace nsfg {
template class Pose2T<double>;
}  // namespace nsfg
