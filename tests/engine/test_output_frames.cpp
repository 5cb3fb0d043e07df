// output.frame (graph.hpp's RunPlan::output_frame): the trajectory files and reference.* hold the body's pose or a
// sensor frame's; with the IMU's frame, the EuRoC V1_01 replay compares with vicon2gt's own rows as they are.
#include "test_support.hpp"
#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/nav_math.hpp>

#include <boost/filesystem.hpp>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

using testing::real_plugins;

/// A configuration over the shipped INS-only replay (first 5 s) with `output_yaml` as its output block.
RunPlan euroc_plan(PluginRegistry& r, const std::string& output_yaml) {
  const fs::path file = fs::temp_directory_path() / fs::unique_path("slvnav-frame-%%%%%%%%.yaml");
  std::ofstream(file.string()) << "include: " << SLVNAV_SOURCE_DIR << "/config/euroc/v1_01_ins_only.yaml\n"
                               << "duration_s: 5\noutput: " << output_yaml << "\n";
  struct Remove {
    fs::path p;
    ~Remove() { fs::remove(p); }
  } remove{file};
  return build_plan(file.string(), r);
}

struct Pose {
  std::string t;  ///< as written: seconds with nine decimals (TUM), or nanoseconds (vicon2gt), digits only here
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
};

/// The first data row of a TUM file (t x y z qx qy qz qw), and the comment lines before it.
Pose first_tum_row(const fs::path& file, std::string* comments = nullptr) {
  std::ifstream in(file.string());
  std::string line;
  while (std::getline(in, line) && line.rfind("#", 0) == 0)
    if (comments) *comments += line + "\n";
  std::istringstream row(line);
  Pose p;
  double qx, qy, qz, qw;
  row >> p.t;
  p.t.erase(std::remove(p.t.begin(), p.t.end(), '.'), p.t.end());
  row >> p.p.x() >> p.p.y() >> p.p.z() >> qx >> qy >> qz >> qw;
  p.q = Eigen::Quaterniond(qw, qx, qy, qz);
  return p;
}

/// vicon2gt's first row as the file gives it: the IMU frame's pose in the Vicon world.
Pose first_vicon2gt_row() {
  std::ifstream in(std::string(SLVNAV_SOURCE_DIR) + "/config/euroc/V1_01_easy/groundtruth_vicon2gt.csv");
  std::string line;
  std::getline(in, line);  // header
  std::getline(in, line);
  for (char& c : line)
    if (c == ',') c = ' ';
  std::istringstream row(line);
  double qw, qx, qy, qz;
  Pose p;
  row >> p.t >> p.p.x() >> p.p.y() >> p.p.z() >> qw >> qx >> qy >> qz;
  p.q = Eigen::Quaterniond(qw, qx, qy, qz);
  return p;
}

double angle_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) * 180.0 / M_PI;
}

fs::path run_into_folder(const RunPlan& plan, PluginRegistry& r) {
  const fs::path out = fs::temp_directory_path() / fs::unique_path("slvnav-frame-out-%%%%%%%%");
  write_outputs(out.string(), plan, r, run_comparison(plan, r, {}, 1), {});
  return out;
}

TEST(OutputFrames, TheImuFrameMatchesTheDatasetsGroundTruthAndTheBodyFrameDoesNot) {
  PluginRegistry r = real_plugins();
  ASSERT_NE(r.find("imu_csv"), nullptr) << "the csv_io plugin is not built in " SLVNAV_BINARY_DIR "/plugins";
  const Pose gt = first_vicon2gt_row();

  const RunPlan imu_frame = euroc_plan(r, "{frame: imu}");
  EXPECT_EQ(imu_frame.output_frame, "imu");
  const fs::path out = run_into_folder(imu_frame, r);
  std::string comments;
  const Pose ref = first_tum_row(out / "reference.tum", &comments);
  const Pose est = first_tum_row(out / "ins_only" / "trajectory.tum");
  std::ifstream summary((out / "summary.json").string());
  const std::string summary_text((std::istreambuf_iterator<char>(summary)), std::istreambuf_iterator<char>());
  fs::remove_all(out);
  // reference.tum is vicon2gt's own row (to the files' 6 and 9 decimals), in the dataset's frame.
  EXPECT_EQ(ref.t, gt.t);  // to the nanosecond
  EXPECT_LT((ref.p - gt.p).norm(), 1e-6);
  EXPECT_LT(angle_deg(ref.q, gt.q), 1e-5);
  // The INS starts on vicon2gt (initial_state from mocap) at the first IMU sample, which is vicon2gt's first time.
  EXPECT_LT(angle_deg(est.q, gt.q), 1e-5);
  EXPECT_LT((est.p - gt.p).norm(), 1e-6);
  EXPECT_NE(comments.find("the sensor frame of node 'imu'"), std::string::npos) << comments;
  EXPECT_NE(summary_text.find("\"trajectory_frame\": \"imu\""), std::string::npos);

  // The default, slvnav's forward-left-up body: EuRoC's IMU x points up, so the same pose reads far from the file.
  const RunPlan body = euroc_plan(r, "{frame: body}");
  const fs::path out_body = run_into_folder(body, r);
  std::string body_comments;
  const Pose ref_body = first_tum_row(out_body / "reference.tum", &body_comments);
  fs::remove_all(out_body);
  EXPECT_LT((ref_body.p - gt.p).norm(), 1e-6);  // sensor_to_body has no lever arm: positions agree
  EXPECT_GT(angle_deg(ref_body.q, gt.q), 90.0);
  EXPECT_NE(body_comments.find("slvnav's body frame (x forward, y left, z up)"), std::string::npos) << body_comments;
}

TEST(OutputFrames, AFrameThatNamesNoSensorFrameIsRefusedAtItsPlace) {
  PluginRegistry r = real_plugins();
  ASSERT_NE(r.find("imu_csv"), nullptr);
  try {
    euroc_plan(r, "{frame: imuu}");
    ADD_FAILURE() << "an unknown node was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(":3:17: error: output.frame 'imuu': no scenario node of that name; did you "
                                         "mean 'imu'? (body, or one of: imu, mocap)"),
              std::string::npos) << e.what();
  }
  // The paper's truth node has no sensor_to_body: it defines no sensor frame.
  const fs::path file = fs::temp_directory_path() / fs::unique_path("slvnav-frame-%%%%%%%%.yaml");
  std::ofstream(file.string()) << "include: " << SLVNAV_SOURCE_DIR << "/config/paper/compare.yaml\n"
                               << "output: {frame: truth}\n";
  try {
    build_plan(file.string(), r);
    ADD_FAILURE() << "a node without sensor_to_body was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("output.frame 'truth': node 'truth' (type paper_trajectory) has no "
                                         "sensor_to_body parameter"),
              std::string::npos) << e.what();
  }
  fs::remove(file);
}

}  // namespace
}  // namespace slvnav::engine
