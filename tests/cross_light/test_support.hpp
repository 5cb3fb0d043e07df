// Helpers of the cross_light tests that the SDK test kit (slvnav/testing.hpp: Params from YAML, the recording
// Reporter and Emitter) does not provide.
#pragma once

#include <vector>

namespace slvnav::cross_light::test {

/// Appends the raw bytes of a value (for same-seed-same-bytes checks).
template <typename T>
void append_bytes(std::vector<unsigned char>& out, const T& v) {
  const auto* p = reinterpret_cast<const unsigned char*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}

}  // namespace slvnav::cross_light::test
