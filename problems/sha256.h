// SHA-256 (FIPS 180-4) of a byte string, as 64 lower-case hex digits. Used
// for provenance: the content address of a graph (its canonical .fg text)
// in reference certificates and the reference store.
#pragma once

#include <string>
#include <string_view>

namespace nsfg {

std::string Sha256Hex(std::string_view data);

}  // namespace nsfg
