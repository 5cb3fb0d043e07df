// Helpers of the csv_io tests: where their data files are. The engine's side of a source (Params from YAML text,
// the recording Reporter and Emitter, run_source) comes from the SDK test kit (slvnav/testing.hpp).
#pragma once

#include <slvnav/testing.hpp>

#include <string>

namespace slvnav::csv_io::test {

inline std::string data_path(const std::string& name) { return std::string(SLVNAV_TEST_DATA_DIR) + "/" + name; }

}  // namespace slvnav::csv_io::test
