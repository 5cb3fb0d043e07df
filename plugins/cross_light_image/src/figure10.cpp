// Figure 10 overlays of the detector (see figure10.hpp).
#include <slvnav_cross_light_image/figure10.hpp>
#include <slvnav_cross_light_image/png_io.hpp>

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace slvnav::cross_light_image {

namespace {

constexpr int kShift = 4;  // cv::line / cv::circle sub-pixel bits: coordinates in 1/16 px
constexpr double kScale = 1 << kShift;

cv::Point fixed(const Vec2& p) {
  return cv::Point(static_cast<int>(std::lround(p.x() * kScale)), static_cast<int>(std::lround(p.y() * kScale)));
}

void segment(cv::Mat& panel, const Vec2& a, const Vec2& b, const cv::Scalar& colour, int thickness = 1) {
  cv::line(panel, fixed(a), fixed(b), colour, thickness, cv::LINE_AA, kShift);
}

void mark(cv::Mat& panel, const Vec2& p, const cv::Scalar& colour, const std::string& label) {
  cv::circle(panel, fixed(p), static_cast<int>(5 * kScale), colour, 2, cv::LINE_AA, kShift);
  cv::putText(panel, label, cv::Point(static_cast<int>(p.x()) + 8, static_cast<int>(p.y()) - 8),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv::LINE_AA);
}

void caption(cv::Mat& panel, const std::string& text) {
  cv::putText(panel, text, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(panel, text, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
}

}  // namespace

Status write_figure10(const std::string& path, const GrayImage& image, const CrossDetector& detector,
                      DetectReason reason, const Detection& d, const std::string& title) {
  if (image.width < 2 || image.height < 2 || image.pixels.size() < static_cast<std::size_t>(image.stride) * image.height)
    return Status::error(path + ": no image to draw");
  const int w = image.width, h = image.height;
  const cv::Mat grey(h, w, CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()), static_cast<std::size_t>(image.stride));
  cv::Mat canvas(2 * h, 2 * w, CV_8UC3);
  cv::Mat panels[4];
  for (int i = 0; i < 4; ++i) {
    panels[i] = canvas(cv::Rect((i % 2) * w, (i / 2) * h, w, h));
    cv::cvtColor(grey, panels[i], cv::COLOR_GRAY2BGR);
  }
  const cv::Scalar cyan(255, 255, 0), red(0, 0, 255), magenta(255, 0, 255), green(0, 220, 0), blue(255, 128, 0),
      yellow(0, 220, 220);

  caption(panels[0], "(a) " + title);

  const std::vector<CrossDetector::HoughPiece> pieces = detector.hough_pieces();
  for (const CrossDetector::HoughPiece& p : pieces) segment(panels[1], p.a, p.b, cyan);
  caption(panels[1], "(b) Hough pieces: " + std::to_string(pieces.size()));

  const std::vector<DetectedLine>& lines = detector.lines();
  const bool ok = reason == DetectReason::kOk;
  for (int i = 0; i < static_cast<int>(lines.size()); ++i) {
    const DetectedLine& l = lines[static_cast<std::size_t>(i)];
    cv::Scalar colour = yellow;
    if (ok && i == d.laser[0]) colour = red;
    else if (ok && i == d.laser[1]) colour = magenta;
    else if (ok && i == d.segment_line) colour = green;
    else if (ok && i == d.node_line) colour = blue;
    segment(panels[2], l.centre + l.s_min * l.dir, l.centre + l.s_max * l.dir, colour, 2);
  }
  caption(panels[2], "(c) merged lines: " + std::to_string(lines.size()));

  if (ok) {
    segment(panels[3], d.p1, d.p2, green, 2);
    mark(panels[3], d.p0, red, "P0");
    mark(panels[3], d.p1, magenta, "P1");
    mark(panels[3], d.p2, magenta, "P2");
    mark(panels[3], d.origin, blue, "Oo");
    caption(panels[3], "(d) P0, P1, P2, Oo (track " + std::to_string(d.track) + (d.tracked ? ", continued)" : ", new)"));
  } else {
    caption(panels[3], std::string("(d) no observation: ") + detect_reason_name(reason));
  }
  return write_bgr_png_file(path, canvas.cols, canvas.rows, canvas.data);
}

}  // namespace slvnav::cross_light_image
