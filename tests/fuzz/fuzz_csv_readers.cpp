// libFuzzer target: the imu_csv and mocap_csv sources of plugins/csv_io, driven as the engine drives them
// (slvnav::testing::run_source: configure, start, generate), on arbitrary file contents. They read a path, so each
// input is written to one temporary file first. Formats: imu_csv euroc and generic (whitespace, s, deg/s, g, a header
// line, bad rows refused, no gap limit), mocap_csv euroc_gt, vicon0, vicon2gt, tum and generic (with a clock offset).
// Besides crashes and sanitizer reports, a run that succeeds must emit what the headers promise, checked here:
// timestamps strictly increasing, finite values, and (mocap) a rotation matrix as attitude.
#include "fuzz_check.hpp"
#include <slvnav_csv_io/imu_csv.hpp>
#include <slvnav_csv_io/mocap_csv.hpp>

#include <slvnav/testing.hpp>

#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

using namespace slvnav;
using namespace slvnav::csv_io;

namespace {

std::string file;  // the input's temporary copy
std::vector<Params> imu_params, mocap_params;

void remove_file() {
  std::remove(file.c_str());
  rmdir(file.substr(0, file.rfind('/')).c_str());
}

bool finite(const Vec3& v) { return v.allFinite(); }

void check_imu(const std::vector<ImuSample>& s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    FUZZ_CHECK(finite(s[i].gyro) && finite(s[i].accel));
    if (i > 0) FUZZ_CHECK(s[i].t > s[i - 1].t);
  }
}

void check_poses(const std::vector<PoseSample>& s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    FUZZ_CHECK(s[i].C_bw.allFinite() && finite(s[i].p_w) && finite(s[i].v_w));
    FUZZ_CHECK((s[i].C_bw.transpose() * s[i].C_bw - Mat3::Identity()).norm() < 1e-9);
    FUZZ_CHECK(std::abs(s[i].C_bw.determinant() - 1.0) < 1e-9);
    if (i > 0) FUZZ_CHECK(s[i].t > s[i - 1].t);
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  char dir[] = "/tmp/slvnav_fuzz_csv_XXXXXX";
  if (mkdtemp(dir) == nullptr) {
    std::perror("fuzz_csv_readers: mkdtemp");
    std::abort();
  }
  file = std::string(dir) + "/input.csv";
  std::atexit(remove_file);
  std::ofstream(file).put('\n');  // the parameter checker wants `path` to exist
  const std::string path = "path: " + file + "\n";
  for (const char* yaml : {"format: euroc",
                           "format: generic\ncolumns: t=1,gx=0,gy=2,gz=3,ax=4,ay=5,az=6\ndelimiter: whitespace\n"
                           "time_unit: s\ngyro_unit: deg_s\naccel_unit: g\nskip_header_lines: 1\n"
                           "on_bad_row: error\nmax_gap_s: 0"})
    imu_params.push_back(testing::params_from_yaml(kImuCsvParams, path + yaml));
  for (const char* yaml : {"format: euroc_gt", "format: vicon0", "format: vicon2gt", "format: tum",
                           "format: generic\ntime_offset_s: -0.25"})
    mocap_params.push_back(testing::params_from_yaml(kMocapCsvParams, path + yaml));
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!out) std::abort();
  }
  for (const Params& p : imu_params) {
    ImuCsvSource source;
    const testing::SourceRun run = testing::run_source(source, p, {});
    if (run.status) check_imu(run.out.of<ImuSample>(0));
  }
  for (const Params& p : mocap_params) {
    MocapCsvSource source;
    const testing::SourceRun run = testing::run_source(source, p, {});
    if (run.status) check_poses(run.out.of<PoseSample>(0));
  }
  return 0;
}
