// Images in and out (issue 16 items 1, 2, 5): image_folder reads the EuRoC camera layout and a timestamps file,
// the renderer's write_folder writes that layout, the replay gives the same bytes and the same observations as the
// render, every bad folder gets its message (file and data.csv row), and the detector draws Figure 10.
#include "cli_support.hpp"

#include <slvnav/testing.hpp>
#include <slvnav_cross_light_image/image_folder.hpp>
#include <slvnav_cross_light_image/nodes.hpp>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <sys/stat.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace slvnav::cross_light_image::test {
namespace {

namespace fs = std::filesystem;
using Cli = engine::testing::Outcome;
using engine::testing::run_slvnav;
using slvnav::testing::params_from_yaml;
using slvnav::testing::run_source;
using slvnav::testing::SourceRun;

/// A fresh, empty folder under the system's temporary folder, removed with the test.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/slvnav-image-folder-XXXXXX";
    path_ = ::mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

void write_text(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
}

/// A grey PNG of w x h, value `level` (8 or 16 bit).
void write_png(const fs::path& file, int w, int h, int level, int depth = CV_8U) {
  fs::create_directories(file.parent_path());
  cv::Mat m(h, w, depth, cv::Scalar(level));
  ASSERT_TRUE(cv::imwrite(file.string(), m));
}

/// A level flight at 1.5 m over the grid for `seconds`, 50 Hz truth.
std::vector<std::pair<int, Sample>> truth_flight(double seconds) {
  std::vector<std::pair<int, Sample>> in;
  for (int i = 0; i <= static_cast<int>(seconds * 50); ++i) {
    PoseSample p;
    p.t = from_seconds(i / 50.0);
    p.C_bw = dcm_from_euler(0.02, -0.01, 0.3 + 0.004 * i);
    p.p_w = Vec3(0.2 + 0.01 * i, 0.3 + 0.004 * i, 1.5);
    in.emplace_back(0, p);
  }
  return in;
}

RunContext whole_run() {
  RunContext c;
  c.seed = 7;
  c.t_end = std::numeric_limits<Timestamp>::max();
  return c;
}

SourceRun render(const std::string& extra_yaml, double seconds = 2.0) {
  CrossLightRendererNode node;
  return run_source(node, params_from_yaml(kRendererParams.items, "blur_sigma_px: 0.8\nnoise_sigma: 4\n" + extra_yaml),
                    truth_flight(seconds), whole_run());
}

SourceRun replay(const std::string& yaml) {
  ImageFolderSource node;
  return run_source(node, params_from_yaml(kImageFolderParams, yaml), {}, whole_run());
}

std::vector<CrossLightObservation> detect_all(const std::vector<GrayImage>& images, const std::string& yaml = "") {
  CrossLightDetectorNode node;
  std::vector<std::pair<int, Sample>> in;
  for (const GrayImage& g : images) in.emplace_back(0, g);
  SourceRun run = run_source(node, params_from_yaml(kDetectorParams.items, yaml), in, whole_run());
  EXPECT_TRUE(run.status) << run.status.message();
  return run.out.of<CrossLightObservation>(0);
}

std::string error_of(const SourceRun& run) { return run.status ? std::string("(no error)") : run.status.message(); }

// --- write_folder -> image_folder: the same bytes, the same observations ------------------------------------------

TEST(ImageFolder, RenderedFolderReplaysByteIdentical) {
  TempDir tmp;
  const SourceRun rendered = render("write_folder: " + (tmp / "cam0") + "\n");
  ASSERT_TRUE(rendered.status) << rendered.status.message();
  const std::vector<GrayImage> frames = rendered.out.of<GrayImage>(0);
  ASSERT_GE(frames.size(), 19u);
  // EuRoC's layout: data.csv, data/<t>.png, sensor.yaml; the engine's marker; no temporary left beside it.
  EXPECT_TRUE(fs::is_regular_file(tmp / "cam0/data.csv"));
  EXPECT_TRUE(fs::is_regular_file(tmp / "cam0/sensor.yaml"));
  EXPECT_TRUE(fs::is_regular_file(tmp / "cam0/.slvnav-output"));
  for (const auto& e : fs::directory_iterator(tmp.path())) EXPECT_EQ(e.path().filename(), "cam0");
  std::ifstream csv(tmp / "cam0/data.csv");
  std::string header, first;
  std::getline(csv, header);
  std::getline(csv, first);
  EXPECT_EQ(header, "#timestamp [ns],filename");
  EXPECT_EQ(first, std::to_string(frames[0].t) + "," + std::to_string(frames[0].t) + ".png");
  std::stringstream yaml;
  yaml << std::ifstream(tmp / "cam0/sensor.yaml").rdbuf();
  EXPECT_NE(yaml.str().find("resolution: [640, 480]"), std::string::npos) << yaml.str();
  EXPECT_NE(yaml.str().find("camera_model: pinhole"), std::string::npos);

  // The camera folder, mav0, the sequence folder and data.csv itself all name the same recording.
  fs::create_directories(tmp.path() / "seq/mav0");
  fs::rename(tmp.path() / "cam0", tmp.path() / "seq/mav0/cam0");
  for (const std::string path : {"seq/mav0/cam0", "seq/mav0", "seq", "seq/mav0/cam0/data.csv"}) {
    const SourceRun replayed = replay("path: " + (tmp / path) + "\nimage_width_px: 640\nimage_height_px: 480\n");
    ASSERT_TRUE(replayed.status) << path << ": " << replayed.status.message();
    const std::vector<GrayImage> back = replayed.out.of<GrayImage>(0);
    ASSERT_EQ(back.size(), frames.size()) << path;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      EXPECT_EQ(back[i].t, frames[i].t);
      EXPECT_EQ(back[i].width, frames[i].width);
      EXPECT_EQ(back[i].height, frames[i].height);
      EXPECT_EQ(back[i].stride, frames[i].stride);
      EXPECT_TRUE(back[i].pixels == frames[i].pixels) << path << ": frame " << i << " differs";
    }
    EXPECT_EQ(replayed.reporter.counter("frames_read"), static_cast<std::int64_t>(frames.size()));
  }
  // The detector sees the same: identical observations, bit for bit.
  const std::vector<CrossLightObservation> a = detect_all(frames);
  const std::vector<CrossLightObservation> b =
      detect_all(replay("path: " + (tmp / "seq") + "\n").out.of<GrayImage>(0));
  ASSERT_GE(a.size(), frames.size() / 2);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t, b[i].t);
    EXPECT_EQ(a[i].track, b[i].track);
    for (const auto& [x, y] : {std::pair{a[i].p0_px, b[i].p0_px}, std::pair{a[i].p1_px, b[i].p1_px},
                               std::pair{a[i].p2_px, b[i].p2_px}, std::pair{a[i].origin_px, b[i].origin_px}}) {
      EXPECT_EQ(x.x(), y.x());
      EXPECT_EQ(x.y(), y.y());
    }
  }
}

// EuRoC's own form (tests/cross_light_image/data/euroc_seq, made by make_euroc_cam0.py): CRLF line ends, the
// real header and timestamps, 752 x 480 ramps; the sequence folder named as for csv_io's readers.
TEST(ImageFolder, ReadsEurocsCameraFolder) {
  const std::string seq = std::string(SLVNAV_SOURCE_DIR) + "/tests/cross_light_image/data/euroc_seq";
  const SourceRun run = replay("path: " + seq + "\nimage_width_px: 752\nimage_height_px: 480\n");
  ASSERT_TRUE(run.status) << run.status.message();
  const std::vector<GrayImage> img = run.out.of<GrayImage>(0);
  ASSERT_EQ(img.size(), 2u);
  EXPECT_EQ(img[0].t, 1403715273262142976);  // integer ns, never through double
  EXPECT_EQ(img[1].t, 1403715273312143104);
  for (const GrayImage& g : img) {
    EXPECT_EQ(g.width, 752);
    EXPECT_EQ(g.height, 480);
    EXPECT_EQ(g.stride, 752);
  }
  EXPECT_EQ(img[0].pixels[300 * 752 + 700], 700 % 256);  // column ramp: pixel (u, v) at v * stride + u
  EXPECT_EQ(img[1].pixels[300 * 752 + 700], 300 % 256);  // row ramp
  const SourceRun cam1 = replay("path: " + seq + "\ncamera: cam1\n");
  EXPECT_NE(error_of(cam1).find("holds no cam1 data"), std::string::npos) << error_of(cam1);
}

TEST(ImageFolder, TimestampsFileAndSixteenBit) {
  TempDir tmp;
  write_text(tmp.path() / "times.txt", "# timestamps [ns]\n1000\n2000\n3000\n");
  write_png(tmp.path() / "data/1000.png", 8, 6, 200 * 257, CV_16U);  // 8-bit 200 widened to 16 bits
  write_png(tmp.path() / "data/2000.png", 8, 6, 4095, CV_16U);        // 12-bit white
  write_png(tmp.path() / "data/3000.png", 8, 6, 17);
  SourceRun run = replay("path: " + (tmp / "times.txt") + "\nformat: timestamps\n");
  ASSERT_TRUE(run.status) << run.status.message();
  std::vector<GrayImage> img = run.out.of<GrayImage>(0);
  ASSERT_EQ(img.size(), 3u);
  EXPECT_EQ(img[0].t, 1000);
  EXPECT_EQ(img[0].pixels[0], 200);  // round(255 * 200 * 257 / 65535) = 200: exact
  EXPECT_EQ(img[1].pixels[0], 16);   // round(255 * 4095 / 65535) = 15.93
  EXPECT_EQ(img[2].pixels[5], 17);
  EXPECT_EQ(run.reporter.counter("frames_16bit"), 2);
  run = replay("path: " + (tmp / "times.txt") + "\nformat: timestamps\nwhite_level: 4095\n");
  ASSERT_TRUE(run.status) << run.status.message();
  img = run.out.of<GrayImage>(0);
  EXPECT_EQ(img[1].pixels[0], 255);  // 12-bit data in 16-bit words
  EXPECT_EQ(img[0].pixels[0], 255);  // saturated
  // A separate image folder.
  fs::rename(tmp.path() / "data", tmp.path() / "png");
  run = replay("path: " + (tmp / "times.txt") + "\nformat: timestamps\nimages: " + (tmp / "png") + "\n");
  EXPECT_TRUE(run.status) << run.status.message();
}

// --- bad folders: each gets its message, naming the file and the data.csv row ---------------------------------------

struct BadFolder {
  const char* name;
  std::string data_csv;                    // "" = no data.csv
  std::vector<std::pair<std::string, int>> images;  // file name -> width (height 4); width < 0: garbage bytes
  std::string extra_yaml;
  std::string message;  // expected in the error (with %D% = the camera folder)
};

TEST(ImageFolder, BadFoldersNameFileAndRow) {
  const std::string header = "#timestamp [ns],filename\n";
  const std::vector<BadFolder> cases = {
      {"missing image", header + "100,100.png\n200,200.png\n", {{"100.png", 6}}, "",
       "%D%/data.csv:3: image %D%/data/200.png: cannot open: No such file or directory"},
      {"not a PNG", header + "100,100.png\n", {{"100.png", -1}}, "",
       "%D%/data.csv:2: image %D%/data/100.png is not a PNG file"},
      {"truncated PNG", header + "100,100.png\n", {{"100.png", -2}}, "",
       "%D%/data.csv:2: image %D%/data/100.png cannot be decoded as PNG (a damaged or truncated file?)"},
      {"size against the params", header + "100,100.png\n", {{"100.png", 6}},
       "image_width_px: 640\nimage_height_px: 480\n",
       "%D%/data.csv:2: image %D%/data/100.png is 6x4 px; image_width_px x image_height_px = 640x480"},
      {"size against the first image", header + "100,100.png\n200,200.png\n", {{"100.png", 6}, {"200.png", 7}}, "",
       "%D%/data.csv:3: image %D%/data/200.png is 7x4 px; the first image (line 2) is 6x4"},
      {"backwards timestamp", header + "200,200.png\n100,100.png\n", {{"100.png", 6}, {"200.png", 6}}, "",
       "%D%/data.csv:3: timestamp 100 ns goes backwards (previous row, line 2, has 200 ns) (on_bad_row: error"},
      {"repeated timestamp", header + "100,100.png\n100,100.png\n", {{"100.png", 6}}, "",
       "%D%/data.csv:3: timestamp 100 ns repeats the previous row's (line 2) (on_bad_row: error"},
      {"empty file name", header + "100,\n", {}, "", "%D%/data.csv:2: column filename (index 1) is empty"},
      {"a path as file name", header + "100,../100.png\n", {{"100.png", 6}}, "",
       "%D%/data.csv:2: filename '../100.png' is not a plain file name in %D%/data"},
      {"three columns", header + "100,100.png,x\n", {{"100.png", 6}}, "",
       "%D%/data.csv:2: expected 2 columns, found 3"},
      {"decoded size limit", header + "100,100.png\n200,200.png\n300,300.png\n",
       {{"100.png", 100000}, {"200.png", 100000}, {"300.png", 100000}}, "max_decoded_mib: 1\n",
       "%D%/data.csv:4: image %D%/data/300.png (100000x4 px) would take the decoded images beyond max_decoded_mib = "
       "1 MiB (2 images read); crop with duration_s or raise max_decoded_mib"},
      {"huge declared size", header + "100,100.png\n", {{"100.png", 100001}}, "",
       "%D%/data.csv:2: image %D%/data/100.png declares 100001x4 px, more than 100000 px a side"},
  };
  for (const BadFolder& c : cases) {
    TempDir tmp;
    const fs::path dir = tmp.path() / "cam0";
    fs::create_directories(dir / "data");
    if (!c.data_csv.empty()) write_text(dir / "data.csv", c.data_csv);
    for (const auto& [file, width] : c.images) {
      if (width == -1) {
        write_text(dir / "data" / file, "this is not an image");
      } else if (width == -2) {
        write_png(dir / "data" / file, 64, 64, 9);
        fs::resize_file(dir / "data" / file, 60);
      } else {
        write_png(dir / "data" / file, width, 4, 9);
      }
    }
    const SourceRun run = replay("path: " + dir.string() + "\n" + c.extra_yaml);
    std::string expected = c.message;
    for (std::size_t at; (at = expected.find("%D%")) != std::string::npos;) expected.replace(at, 3, dir.string());
    EXPECT_NE(error_of(run).find(expected), std::string::npos) << c.name << ":\n  got      " << error_of(run)
                                                                << "\n  expected " << expected;
  }
}

// Colour PNGs (3 and 4 channels, 8 and 16 bit) are made grey with OpenCV's BGR2GRAY weights, checked against the
// formula Y = 0.299 R + 0.587 G + 0.114 B itself (colours chosen with Y's fraction away from .5, so that OpenCV's
// fixed-point rounding and the formula's agree), 16-bit Y then scaled by 255 / white_level as grey data is.
TEST(ImageFolder, ColourPngsBecomeGreyWithBgr2GrayWeights) {
  struct Rgb {
    double r, g, b;
  };
  const std::vector<Rgb> colours = {{200, 10, 30}, {3, 250, 17}, {90, 90, 240}, {255, 255, 255}, {0, 0, 0}, {61, 128, 7}};
  const auto luma = [](const Rgb& c) { return 0.299 * c.r + 0.587 * c.g + 0.114 * c.b; };
  for (const Rgb& c : colours) {
    const double y = luma(c);
    ASSERT_GT(std::abs(y - std::floor(y) - 0.5), 0.05) << "pick colours whose grey is not near a rounding tie";
  }
  TempDir tmp;
  std::string csv = "#timestamp [ns],filename\n";
  // Four images per colour: BGR 8 bit, BGRA 8 bit (alpha ignored), BGR 16 bit (v * 257), BGRA 16 bit.
  int t = 100;
  for (const Rgb& c : colours) {
    const int types[4] = {CV_8UC3, CV_8UC4, CV_16UC3, CV_16UC4};
    for (int type : types) {
      const double k = CV_MAT_DEPTH(type) == CV_16U ? 257.0 : 1.0;
      cv::Mat m(4, 6, type, cv::Scalar(c.b * k, c.g * k, c.r * k, 77 * k));
      fs::create_directories(tmp.path() / "cam0/data");
      ASSERT_TRUE(cv::imwrite((tmp.path() / "cam0/data" / (std::to_string(t) + ".png")).string(), m));
      csv += std::to_string(t) + "," + std::to_string(t) + ".png\n";
      t += 100;
    }
  }
  write_text(tmp.path() / "cam0/data.csv", csv);
  const SourceRun run = replay("path: " + (tmp / "cam0") + "\n");
  ASSERT_TRUE(run.status) << run.status.message();
  const std::vector<GrayImage> img = run.out.of<GrayImage>(0);
  ASSERT_EQ(img.size(), 4 * colours.size());
  EXPECT_EQ(run.reporter.counter("frames_16bit"), static_cast<std::int64_t>(2 * colours.size()));
  for (std::size_t i = 0; i < img.size(); ++i) {
    const int expected = static_cast<int>(std::lround(luma(colours[i / 4])));
    ASSERT_EQ(img[i].width, 6);
    ASSERT_EQ(img[i].height, 4);
    for (std::uint8_t v : img[i].pixels) ASSERT_EQ(v, expected) << "image " << i << " (colour " << i / 4 << ")";
  }
  // A grey colour is unchanged: the weights sum to 1.
  EXPECT_DOUBLE_EQ(luma({77, 77, 77}), 77.0);
}

TEST(ImageFolder, MissingDataCsvIsAConfigurationError) {
  TempDir tmp;
  fs::create_directories(tmp.path() / "seq/mav0/cam0/data");
  ImageFolderSource node;
  const Status st = node.configure(params_from_yaml(kImageFolderParams, "path: " + (tmp / "seq") + "\n"));
  ASSERT_FALSE(st);
  EXPECT_NE(st.message().find("path: folder '" + (tmp / "seq") + "' holds no cam0 data: looked for data.csv, "
                              "cam0/data.csv and mav0/cam0/data.csv in it"),
            std::string::npos)
      << st.message();
  write_text(tmp.path() / "seq/mav0/cam0/data.csv", "#timestamp [ns],filename\n");
  fs::remove_all(tmp.path() / "seq/mav0/cam0/data");
  const Status no_images = node.configure(params_from_yaml(kImageFolderParams, "path: " + (tmp / "seq") + "\n"));
  EXPECT_NE(no_images.message().find("images: folder '" + (tmp / "seq/mav0/cam0/data") + "' does not exist"),
            std::string::npos)
      << no_images.message();
  fs::create_directories(tmp.path() / "seq/mav0/cam0/data");
  const SourceRun empty = replay("path: " + (tmp / "seq") + "\n");
  EXPECT_NE(error_of(empty).find(tmp / "seq/mav0/cam0/data.csv" + ": no data rows (1 line of header"),
            std::string::npos)
      << error_of(empty);
}

TEST(ImageFolder, AFifoAsAnImageIsRefusedUnopened) {
  TempDir tmp;
  write_text(tmp.path() / "cam0/data.csv", "#timestamp [ns],filename\n100,100.png\n");
  fs::create_directories(tmp.path() / "cam0/data");
  ASSERT_EQ(::mkfifo((tmp / "cam0/data/100.png").c_str(), 0600), 0);
  const SourceRun run = replay("path: " + (tmp / "cam0") + "\n");  // would block forever if it were opened
  EXPECT_NE(error_of(run).find(tmp / "cam0/data.csv" + ":2: image " + (tmp / "cam0/data/100.png") +
                               ": not a regular file (a FIFO)"),
            std::string::npos)
      << error_of(run);
}

// --- write_folder refuses what the engine's output folder refuses, and a failed run leaves nothing ---------------

TEST(WriteFolder, RefusesAForeignFolderAndLeavesNothingOnFailure) {
  TempDir tmp;
  write_text(tmp.path() / "notes/todo.txt", "mine");
  CrossLightRendererNode node;
  const Status st = node.configure(params_from_yaml(kRendererParams.items, "write_folder: " + (tmp / "notes") + "\n"));
  ASSERT_FALSE(st);
  EXPECT_NE(st.message().find("write_folder: output folder '" + (tmp / "notes") +
                              "' exists and was not written by slvnav (it holds no .slvnav-output and is not empty)"),
            std::string::npos)
      << st.message();
  EXPECT_NE(st.message().find("choose another write_folder"), std::string::npos) << st.message();

  // A run that starts but never finishes (an error upstream): no folder, no temporary.
  CrossLightRendererNode aborted;
  ASSERT_TRUE(aborted.configure(params_from_yaml(kRendererParams.items, "write_folder: " + (tmp / "cam0") + "\n")));
  slvnav::testing::RecordingReporter rep;
  RunContext ctx = whole_run();
  ctx.reporter = &rep;
  ASSERT_TRUE(aborted.start(ctx));
  slvnav::testing::RecordingEmitter out;
  for (const auto& [port, s] : truth_flight(1.0)) ASSERT_TRUE(aborted.consume(port, s, out));
  aborted.stop();
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(tmp.path())) left.push_back(e.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"notes"});

  // A recording replaces the previous recording (it holds the marker) in one swap.
  ASSERT_TRUE(render("write_folder: " + (tmp / "cam0") + "\n", 0.5).status);
  const SourceRun again = render("write_folder: " + (tmp / "cam0") + "\n", 1.0);
  ASSERT_TRUE(again.status) << again.status.message();
  EXPECT_EQ(replay("path: " + (tmp / "cam0") + "\n").out.of<GrayImage>(0).size(), again.out.of<GrayImage>(0).size());
}

// --- Figure 10 --------------------------------------------------------------------------------------------------

TEST(Figure10, DetectorDrawsTheChosenFrames) {
  TempDir tmp;
  const std::vector<GrayImage> frames = render("").out.of<GrayImage>(0);
  ASSERT_GE(frames.size(), 6u);
  detect_all(frames, "figure10_frames: [0, 5]\nfigure10_folder: " + (tmp / "fig") + "\n");
  for (int k : {0, 5}) {
    const fs::path file = tmp.path() / ("fig/figure10_frame" + std::to_string(k) + ".png");
    const cv::Mat m = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(m.empty()) << file;
    EXPECT_EQ(m.cols, 2 * 640);
    EXPECT_EQ(m.rows, 2 * 480);
    EXPECT_EQ(m.channels(), 3);
  }
  EXPECT_FALSE(fs::exists(tmp.path() / "fig/figure10_frame1.png"));
  CrossLightDetectorNode node;
  const Status lone = node.configure(params_from_yaml(kDetectorParams.items, "figure10_frames: [3]\n"));
  EXPECT_EQ(lone.message(), "figure10_frames: needs figure10_folder (where the PNGs go)");
  const Status half = node.configure(
      params_from_yaml(kDetectorParams.items, "figure10_frames: [2.5]\nfigure10_folder: " + (tmp / "f") + "\n"));
  EXPECT_NE(half.message().find("figure10_frames: 2.500000 is not a frame index"), std::string::npos) << half.message();
}

// `slvnav figure10 FILE --frame K`: Figure 10 of frame K of config/paper/images.yaml without editing the YAML. The
// camera's own recording of the same run (write_folder) gives the raw frame K: panel (a) is that frame (below its
// caption), and panels (b) and (c) differ from it where the Hough pieces and the lines are drawn.
TEST(Figure10, CommandDrawsOneFrameOfTheImageChain) {
  TempDir tmp;
  write_text(tmp.path() / "images.yaml", "include: " + std::string(SLVNAV_SOURCE_DIR) +
                                             "/config/paper/images.yaml\nscenario:\n"
                                             "  camera: {params: {write_folder: cam0}}\n");
  const int k = 12;
  const Cli cli = run_slvnav("", "figure10 " + (tmp / "images.yaml") + " --frame " + std::to_string(k) + " --out " +
                                     (tmp / "fig"));
  ASSERT_EQ(cli.code, 0) << cli.output;
  const std::string png = tmp / ("fig/figure10_frame" + std::to_string(k) + ".png");
  EXPECT_NE(cli.output.find("figure10: " + png), std::string::npos) << cli.output;
  const cv::Mat fig = cv::imread(png, cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(fig.empty()) << png;
  ASSERT_EQ(fig.cols, 2 * 640);
  ASSERT_EQ(fig.rows, 2 * 480);
  ASSERT_EQ(fig.channels(), 3);
  // Only the frames up to K ran (the camera at 10 Hz, the run cropped one period and a half after frame K).
  std::ifstream csv(tmp / "cam0/data.csv");
  std::vector<std::string> rows;
  for (std::string line; std::getline(csv, line);)
    if (!line.empty() && line[0] != '#') rows.push_back(line);
  ASSERT_GE(rows.size(), static_cast<std::size_t>(k + 1));
  EXPECT_LE(rows.size(), static_cast<std::size_t>(k + 2));
  const std::string name = rows[static_cast<std::size_t>(k)].substr(rows[static_cast<std::size_t>(k)].find(',') + 1);
  const cv::Mat raw = cv::imread(tmp / ("cam0/data/" + name), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(raw.empty());
  // Pixels of panel i that differ from the raw frame (grey drawn as B = G = R), rows from `top` down.
  const auto differing = [&](int panel, int top) {
    int n = 0;
    for (int v = top; v < 480; ++v)
      for (int u = 0; u < 640; ++u) {
        const cv::Vec3b c = fig.at<cv::Vec3b>((panel / 2) * 480 + v, (panel % 2) * 640 + u);
        const int g = raw.at<std::uint8_t>(v, u);
        if (c[0] != g || c[1] != g || c[2] != g) ++n;
      }
    return n;
  };
  EXPECT_EQ(differing(0, 30), 0) << "panel (a) is the frame itself below its caption";
  EXPECT_GT(differing(1, 30), 2000) << "panel (b): the Hough pieces";
  EXPECT_GT(differing(2, 30), 4000) << "panel (c): the merged lines";
  EXPECT_GT(differing(3, 30), 1000) << "panel (d): the features";

  // A frame the chain does not reach, a file without a detector, a missing --frame.
  write_text(tmp.path() / "short.yaml", "include: " + std::string(SLVNAV_SOURCE_DIR) +
                                            "/config/paper/images.yaml\nduration_s: 1\n");
  const Cli past = run_slvnav("", "figure10 " + (tmp / "short.yaml") + " --frame 40 --out " + (tmp / "fig2"));
  EXPECT_EQ(past.code, 1) << past.output;
  EXPECT_NE(past.output.find("received 11 images (frames 0-10); there is no frame 40 to draw"), std::string::npos)
      << past.output;
  const Cli none = run_slvnav("", "figure10 " + std::string(SLVNAV_SOURCE_DIR) + "/config/paper/compare.yaml --frame 1");
  EXPECT_EQ(none.code, 2) << none.output;
  EXPECT_NE(none.output.find("has no cross_light_detector node"), std::string::npos) << none.output;
  const Cli no_frame = run_slvnav("", "figure10 " + (tmp / "short.yaml"));
  EXPECT_EQ(no_frame.code, 2) << no_frame.output;
  EXPECT_NE(no_frame.output.find("figure10 needs --frame K"), std::string::npos) << no_frame.output;
}

// validate (and validate --dry-run, which runs the scenario) writes no file: neither the renderer's write_folder nor
// the detector's Figure 10 files nor the output folder; the same file then run writes both.
TEST(Figure10, ValidateWritesNoFiles) {
  TempDir tmp;
  write_text(tmp.path() / "record.yaml", "include: " + std::string(SLVNAV_SOURCE_DIR) +
                                             "/config/paper/images.yaml\nduration_s: 1\nscenario:\n"
                                             "  camera: {params: {write_folder: cam0}}\n"
                                             "  detector: {params: {figure10_frames: [2], figure10_folder: fig}}\n");
  const auto listing = [&] {
    std::vector<std::string> names;
    for (const auto& e : fs::recursive_directory_iterator(tmp.path())) names.push_back(e.path().filename().string());
    return names;
  };
  for (const char* flags : {"", " --dry-run"}) {
    const Cli v = run_slvnav("", "validate " + (tmp / "record.yaml") + flags + " --out " + (tmp / "out"));
    ASSERT_EQ(v.code, 0) << v.output;
    EXPECT_EQ(listing(), std::vector<std::string>{"record.yaml"}) << "validate" << flags;
  }
  const Cli run = run_slvnav("", "run " + (tmp / "record.yaml") + " --method kf_floor_images --quiet --out " + (tmp / "out"));
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_TRUE(fs::is_regular_file(tmp / "cam0/data.csv"));
  EXPECT_TRUE(fs::is_regular_file(tmp / "fig/figure10_frame2.png"));
}

// --- through the program: render -> folder -> image_folder -> detector == render -> detector ------------------------

std::string file_bytes(const fs::path& p) {
  std::stringstream s;
  s << std::ifstream(p, std::ios::binary).rdbuf();
  return s.str();
}

TEST(ImageReplay, ProgramGivesIdenticalOutputsFromTheFolder) {
  TempDir tmp;
  const std::string images = std::string(SLVNAV_SOURCE_DIR) + "/config/paper/images.yaml";
  write_text(tmp.path() / "record.yaml", "include: " + images +
                                             "\nduration_s: 4\nscenario:\n  camera: {params: {write_folder: cam0}}\n"
                                             "  detector: {params: {figure10_frames: [10], figure10_folder: fig}}\n");
  write_text(tmp.path() / "replay.yaml",
             "include: " + std::string(SLVNAV_SOURCE_DIR) + "/config/paper/images_replay.yaml\nduration_s: 4\n"
             "scenario:\n  camera: {params: {path: cam0}}\n");
  const Cli rec = run_slvnav("", "run " + (tmp / "record.yaml") + " --method kf_floor_images --quiet --out " + (tmp / "a"));
  ASSERT_EQ(rec.code, 0) << rec.output;
  const Cli rep = run_slvnav("", "run " + (tmp / "replay.yaml") + " --method kf_floor_images --quiet --out " + (tmp / "b"));
  ASSERT_EQ(rep.code, 0) << rep.output;
  int compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(tmp.path() / "a")) {
    const std::string name = e.path().filename().string();
    if (!e.is_regular_file() || name == "summary.json" || name == "summary.txt" || name[0] == '.') continue;
    const fs::path other = tmp.path() / "b" / fs::relative(e.path(), tmp.path() / "a");
    ASSERT_TRUE(fs::exists(other)) << other;
    EXPECT_TRUE(file_bytes(e.path()) == file_bytes(other)) << "differs: " << fs::relative(e.path(), tmp.path() / "a");
    ++compared;
  }
  EXPECT_GE(compared, 3);
  // Figure 10 of frame 10 of config/paper/images.yaml.
  const cv::Mat fig = cv::imread(tmp / "fig/figure10_frame10.png", cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(fig.empty());
  EXPECT_EQ(fig.cols, 1280);
  EXPECT_EQ(fig.rows, 960);
}

// Through the program: a refused write_folder is a configuration error (exit 2) before anything is written, and
// a recording of a folder that is not there yet creates it.
TEST(ImageReplay, ProgramRefusesAForeignWriteFolder) {
  TempDir tmp;
  write_text(tmp.path() / "notes/todo.txt", "mine");
  write_text(tmp.path() / "record.yaml", "include: " + std::string(SLVNAV_SOURCE_DIR) +
                                             "/config/paper/images.yaml\nduration_s: 1\nscenario:\n"
                                             "  camera: {params: {write_folder: notes}}\n");
  const Cli rec = run_slvnav("", "run " + (tmp / "record.yaml") + " --method kf_floor_images --quiet --out " + (tmp / "a"));
  EXPECT_EQ(rec.code, 2) << rec.output;
  EXPECT_NE(rec.output.find("write_folder: output folder '" + (tmp / "notes") + "' exists and was not written by "
                            "slvnav"),
            std::string::npos)
      << rec.output;
  EXPECT_EQ(file_bytes(tmp.path() / "notes/todo.txt"), "mine");
  EXPECT_FALSE(fs::exists(tmp.path() / "a"));
}

// The recording config/paper/images_replay.yaml ships is images.yaml's first 1 s (without pixel noise) as rendered now (pixels, not PNG
// bytes: the encoder's output may differ between libpng/zlib versions, the decoded image may not).
TEST(ImageReplay, ShippedRecordingIsTheRender) {
  TempDir tmp;
  write_text(tmp.path() / "record.yaml", "include: " + std::string(SLVNAV_SOURCE_DIR) +
                                             "/config/paper/images.yaml\nduration_s: 1\nscenario:\n"
                                             "  camera: {params: {write_folder: cam0, noise_sigma: 0}}\n");
  const Cli rec = run_slvnav("", "run " + (tmp / "record.yaml") + " --method kf_floor_images --quiet --out " + (tmp / "a"));
  ASSERT_EQ(rec.code, 0) << rec.output;
  const std::vector<GrayImage> fresh = replay("path: " + (tmp / "cam0") + "\n").out.of<GrayImage>(0);
  const SourceRun shipped_run =
      replay("path: " + std::string(SLVNAV_SOURCE_DIR) + "/tests/cross_light_image/data/images_1s\n");
  ASSERT_TRUE(shipped_run.status) << shipped_run.status.message();
  const std::vector<GrayImage> shipped = shipped_run.out.of<GrayImage>(0);
  ASSERT_EQ(fresh.size(), 11u);
  ASSERT_EQ(shipped.size(), fresh.size());
  for (std::size_t i = 0; i < fresh.size(); ++i) {
    EXPECT_EQ(shipped[i].t, fresh[i].t);
    EXPECT_TRUE(shipped[i].pixels == fresh[i].pixels)
        << "frame " << i << " of tests/cross_light_image/data/images_1s is not the render any more: re-record it "
        << "(plugins/cross_light_image/README.md, write_folder) and say why in the commit";
  }
}

}  // namespace
}  // namespace slvnav::cross_light_image::test
