// The output folder written as the methods run (RowPolicy::kWrite, `slvnav compare`) against the same comparison
// held in memory and written at the end (kKeep): the same bytes in every file, for any thread count; the numbers of
// a comparison whose rows were dropped (kDrop, Monte Carlo) are those of the others; StreamedFile's bytes do not
// depend on how the text was split; a Stream keeps IMU and pose samples in their own types and gives them back as
// they were pushed; what nothing reads after the scenario is released, and still counted.
#include "test_support.hpp"

#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/output_folder.hpp>
#include <slvnav/engine/streamed_file.hpp>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <map>
#include <string>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

std::string read(const fs::path& p) {
  std::ifstream in(p.string(), std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// relative path -> bytes of every file below `dir`.
std::map<std::string, std::string> files_below(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (fs::recursive_directory_iterator it(dir), end; it != end; ++it)
    if (fs::is_regular_file(it->path())) out[it->path().lexically_relative(dir).generic_string()] = read(it->path());
  return out;
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / fs::unique_path("slvnav-streamed-%%%%-%%%%");
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    boost::system::error_code ec;
    fs::remove_all(path, ec);
  }
};

RunPlan basic_plan(PluginRegistry& r) {
  Diagnostics d;
  const std::string file = testing::data_file("valid/basic.yaml");
  return build_plan_from_tree(load_config_file(file, d), file, r);
}

TEST(Stream, KeepsEachKindAndGivesBackWhatWasPushed) {
  Stream imu(SampleKind::kImu), poses(SampleKind::kPose), slv(SampleKind::kSlv);
  for (int k = 1; k <= 5; ++k) {
    imu.push(ImuSample{k * 10, Vec3(k, 0, 0), Vec3(0, 0, 9.8)});
    PoseSample p;
    p.t = k * 20;
    p.p_w = Vec3(0, k, 0);
    p.flags = PoseSample::kHasVelocity;
    poses.push(p);
    SlvMeasurement m;
    m.t = k * 30;
    m.height = 0.5 * k;
    slv.push(m);
  }
  // Each in its own type: the vector of the stream's kind, and only that one.
  EXPECT_EQ(imu.imu().size(), 5u);
  EXPECT_EQ(poses.poses().size(), 5u);
  EXPECT_EQ(slv.of<SlvMeasurement>().size(), 5u);
  EXPECT_EQ(slv.samples.index(), static_cast<std::size_t>(SampleKind::kSlv));
  EXPECT_THROW(imu.poses(), std::bad_variant_access);
  for (int k = 0; k < static_cast<int>(std::variant_size_v<Sample>); ++k) {
    const Stream s{static_cast<SampleKind>(k)};
    EXPECT_EQ(s.samples.index(), static_cast<std::size_t>(k));
    EXPECT_TRUE(s.empty());
  }
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(imu.time(i), static_cast<Timestamp>(10 * (i + 1)));
    EXPECT_EQ(poses.time(i), static_cast<Timestamp>(20 * (i + 1)));
    EXPECT_EQ(slv.time(i), static_cast<Timestamp>(30 * (i + 1)));
    const Sample a = imu.sample(i), b = poses.sample(i), c = slv.sample(i);
    EXPECT_EQ(std::get<ImuSample>(a).gyro.x(), static_cast<double>(i + 1));
    EXPECT_EQ(std::get<PoseSample>(b).p_w.y(), static_cast<double>(i + 1));
    EXPECT_EQ(std::get<PoseSample>(b).flags, PoseSample::kHasVelocity);
    EXPECT_EQ(std::get<SlvMeasurement>(c).height, 0.5 * static_cast<double>(i + 1));
  }
  imu.crop_after(30);
  poses.crop_after(40);
  slv.crop_after(29);
  EXPECT_EQ(imu.size(), 3u);
  EXPECT_EQ(poses.size(), 2u);
  EXPECT_EQ(slv.size(), 0u);
  EXPECT_TRUE(slv.empty());
  // Released, a stream holds nothing and still counts what it recorded.
  poses.release();
  EXPECT_TRUE(poses.empty() && poses.poses().capacity() == 0);
  EXPECT_EQ(poses.recorded(), 2u);
  EXPECT_EQ(imu.recorded(), 3u);
}

TEST(StreamedFile, BytesDoNotDependOnHowTheTextWasSplit) {
  TempDir tmp;
  std::string whole;
  for (int i = 0; i < 1000; ++i) whole += "row " + std::to_string(i) + ",1.25,-3\n";
  for (std::size_t flush : {std::size_t{1}, std::size_t{7}, std::size_t{4096}, StreamedFile::kFlushBytes}) {
    const fs::path p = tmp.path / ("f" + std::to_string(flush));
    StreamedFile f(p.string(), flush);
    for (std::size_t pos = 0; pos < whole.size(); pos += 13) f.write(std::string_view(whole).substr(pos, 13));
    f.close();
    EXPECT_EQ(read(p), whole) << "flush every " << flush << " bytes";
  }
  StreamedFile empty((tmp.path / "empty").string());
  empty.close();
  EXPECT_TRUE(fs::exists(tmp.path / "empty"));
  EXPECT_EQ(fs::file_size(tmp.path / "empty"), 0u);
}

TEST(StreamedFile, AFileThatCannotBeCreatedIsNamed) {
  TempDir tmp;
  const std::string p = (tmp.path / "no_such_folder" / "f.csv").string();
  try {
    StreamedFile f(p);
    ADD_FAILURE() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

TEST(StreamedOutput, WrittenAsTheMethodsRunEqualsWrittenAtTheEnd) {
  PluginRegistry r = testing::test_registry();
  const RunPlan plan = basic_plan(r);
  TempDir tmp;
  write_outputs((tmp.path / "kept").string(), plan, r, run_comparison(plan, r, {}, 1), {});
  const std::map<std::string, std::string> kept = files_below(tmp.path / "kept");
  // Every kind of file is there: a filtered method's updates.csv, a pose-channel method's trajectory, the reference.
  for (const char* f : {"summary.json", "table.txt", "reference.csv", "reference.tum", "fused/updates.csv",
                        "fused/errors.csv", "fixes_only/trajectory.tum", "dead_reckoning/trajectory.csv"})
    EXPECT_EQ(kept.count(f), 1u) << f;
  EXPECT_EQ(kept.count("dead_reckoning/updates.csv"), 0u);  // no aiding epochs, no file
  for (int threads : {1, 3}) {
    const fs::path out = tmp.path / ("written_" + std::to_string(threads));
    StagedFolder folder(out.string());
    const ComparisonResult res =
        run_comparison(plan, r, {}, threads, {}, RowOutput{RowPolicy::kWrite, folder.path().string()});
    EXPECT_EQ(res.rows, RowPolicy::kWrite);
    for (const MethodResult& m : res.methods) {
      EXPECT_TRUE(m.trajectory.empty() && m.updates.empty()) << m.name << ": rows written are not kept";
      EXPECT_GT(m.points, 0u) << m.name;
    }
    for (const Evaluation& ev : res.evaluations) EXPECT_TRUE(ev.series.empty());
    write_outputs(folder, plan, r, res, {});
    std::map<std::string, std::string> written = files_below(out);
    ASSERT_EQ(written.size(), kept.size()) << threads << " thread(s)";
    for (const auto& f : kept) EXPECT_TRUE(written[f.first] == f.second) << f.first << ", " << threads << " thread(s)";
  }
  // A result written as it ran is committed with its own folder only.
  StagedFolder other((tmp.path / "other").string());
  const ComparisonResult res = run_comparison(plan, r, {0}, 1, {}, RowOutput{RowPolicy::kWrite, other.path().string()});
  EXPECT_THROW(write_outputs((tmp.path / "third").string(), plan, r, res, {0}), std::logic_error);
}

TEST(StreamedOutput, StreamsNothingReadsAreReleasedAndStillCounted) {
  PluginRegistry r = testing::test_registry();
  const RunPlan plan = testing::plan_from_text(
      "schema_version: 1\nduration_s: 5\nscenario:\n  truth: {type: test_truth}\n"
      "  imu: {type: test_imu, inputs: {truth: truth}}\n  fixes: {type: test_fix, inputs: {truth: truth.truth}}\n"
      "reference: truth\nmethods:\n  dr: {propagator: {type: test_propagator}, imu: imu}\n",
      r);
  const ScenarioData kept = run_scenario(plan, r);
  std::vector<std::size_t> counts;
  for (const auto& node : kept.outputs) counts.push_back(node.at(0).size());
  const ScenarioData data = run_scenario(plan, r, true);
  for (std::size_t i = 0; i < plan.nodes.size(); ++i) {
    const Stream& s = data.outputs[i][0];
    EXPECT_GT(counts[i], 0u) << plan.nodes[i].name;
    EXPECT_EQ(s.recorded(), counts[i]) << plan.nodes[i].name;
    // The fixes feed no method: released. The truth (the reference) and the IMU (the method's) are kept.
    EXPECT_EQ(s.size(), plan.nodes[i].name == "fixes" ? 0u : counts[i]) << plan.nodes[i].name;
  }
}

TEST(StreamedOutput, DroppedRowsGiveTheSameNumbers) {
  PluginRegistry r = testing::test_registry();
  const RunPlan plan = basic_plan(r);
  const ComparisonResult kept = run_comparison(plan, r, {}, 2);
  const ComparisonResult dropped = run_comparison(plan, r, {}, 2, {}, RowOutput{RowPolicy::kDrop, {}});
  ASSERT_EQ(kept.methods.size(), dropped.methods.size());
  for (std::size_t m = 0; m < kept.methods.size(); ++m) {
    const MethodResult &a = kept.methods[m], &b = dropped.methods[m];
    EXPECT_EQ(a.points, a.trajectory.size());
    EXPECT_EQ(b.points, a.points);
    EXPECT_TRUE(b.trajectory.empty() && b.updates.empty());
    EXPECT_EQ(a.tally.epochs, a.updates.size());
    EXPECT_EQ(b.tally.epochs, a.tally.epochs);
    EXPECT_EQ(b.tally.formed, a.tally.formed);
    EXPECT_EQ(b.tally.accepted, a.tally.accepted);
    EXPECT_EQ(b.tally.nis_sum_accepted, a.tally.nis_sum_accepted);  // bit for bit: the same sums in the same order
    const Evaluation &ea = kept.evaluations[m], &eb = dropped.evaluations[m];
    EXPECT_EQ(ea.scored, ea.series.size());
    EXPECT_EQ(eb.scored, ea.scored);
    EXPECT_TRUE(eb.series.empty());
    EXPECT_EQ(eb.unscored, ea.unscored);
    for (int c = 0; c < kNumErrorChannels; ++c) {
      EXPECT_EQ(eb.stats[c].rmse, ea.stats[c].rmse);
      EXPECT_EQ(eb.stats[c].mean, ea.stats[c].mean);
      EXPECT_EQ(eb.stats[c].max_abs, ea.stats[c].max_abs);
    }
    EXPECT_EQ(eb.mean_nees_att, ea.mean_nees_att);
    EXPECT_EQ(eb.mean_nees_pos, ea.mean_nees_pos);
    ASSERT_EQ(eb.trajectory.ate.size(), ea.trajectory.ate.size());
    for (std::size_t i = 0; i < ea.trajectory.ate.size(); ++i)
      EXPECT_EQ(eb.trajectory.ate[i].translation_m.rmse, ea.trajectory.ate[i].translation_m.rmse);
  }
  EXPECT_THROW(write_outputs("unused", plan, r, dropped, {}), std::logic_error);
}

}  // namespace
}  // namespace slvnav::engine
