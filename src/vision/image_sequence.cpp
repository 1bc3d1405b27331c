#include "vgrip/vision/image_sequence.hpp"

#include "cv_gray.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <glob.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>
#include <vector>

namespace vgrip {

namespace fs = std::filesystem;

namespace {

bool is_image_name(const fs::path& p) {
  std::string e = p.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e == ".png" || e == ".pgm" || e == ".ppm" || e == ".jpg" || e == ".jpeg" || e == ".bmp" || e == ".tif" || e == ".tiff";
}

}  // namespace

GrayImage gray_from_mat(const cv::Mat& m) {
  cv::Mat g;
  if (m.channels() == 1)
    g = m;
  else
    cv::cvtColor(m, g, m.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  if (g.depth() != CV_8U) g.convertTo(g, CV_8U);
  if (!g.isContinuous()) g = g.clone();
  GrayImage out;
  out.width = g.cols;
  out.height = g.rows;
  out.pixels.assign(g.data, g.data + g.total());
  return out;
}

GrayImage read_gray_image(const std::string& path) {
  const cv::Mat img = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (img.empty()) throw std::runtime_error("image " + path + ": cannot be read as an image");
  return gray_from_mat(img);
}

struct ImageSequence::Impl {
  std::string kind;
  std::string pattern;  // printf
  int next_number = 0, last = -1;
  std::vector<std::string> files;
  std::size_t next_file = 0;
  cv::VideoCapture video;
  int video_index = 0;

  std::string numbered(int n) const {
    std::vector<char> buf(pattern.size() + 32);
    std::snprintf(buf.data(), buf.size(), pattern.c_str(), n);
    return buf.data();
  }
};

ImageSequence::ImageSequence(const std::string& source, int first, int last) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.last = last;
  if (first < 0) throw std::invalid_argument("image sequence: --first must not be negative");
  if (last >= 0 && last < first) throw std::invalid_argument("image sequence: --last before --first");
  const bool printf_pattern = source.find('%') != std::string::npos;
  if (printf_pattern) {
    m.kind = "pattern";
    m.pattern = source;
    m.next_number = first;
    if (!fs::exists(m.numbered(first))) throw std::runtime_error("images " + source + ": no frame " + m.numbered(first));
    return;
  }
  if (fs::is_directory(source)) {
    m.kind = "folder";
    for (const fs::directory_entry& e : fs::directory_iterator(source))
      if (e.is_regular_file() && is_image_name(e.path())) m.files.push_back(e.path().string());
    std::sort(m.files.begin(), m.files.end());
  } else if (source.find_first_of("*?[") != std::string::npos) {
    m.kind = "glob";
    glob_t g{};
    if (::glob(source.c_str(), 0, nullptr, &g) == 0)
      for (std::size_t i = 0; i < g.gl_pathc; ++i) m.files.push_back(g.gl_pathv[i]);
    ::globfree(&g);
    std::sort(m.files.begin(), m.files.end());
  } else if (fs::is_regular_file(source) && !is_image_name(source)) {
    m.kind = "video";
    if (!m.video.open(source)) throw std::runtime_error("video " + source + ": OpenCV cannot open it");
    for (int i = 0; i < first; ++i)
      if (!m.video.grab()) throw std::runtime_error("video " + source + ": fewer than --first frames");
    m.video_index = first;
    return;
  } else if (fs::is_regular_file(source)) {
    m.kind = "glob";
    m.files.push_back(source);
  } else {
    throw std::runtime_error("images " + source + ": no such file, folder or pattern");
  }
  if (m.files.empty()) throw std::runtime_error("images " + source + ": no image files");
  m.next_file = static_cast<std::size_t>(first);
  m.next_number = first;
  if (m.next_file >= m.files.size()) throw std::runtime_error("images " + source + ": fewer than --first frames");
}

ImageSequence::~ImageSequence() = default;

const std::string& ImageSequence::kind() const { return impl_->kind; }

std::optional<SequenceFrame> ImageSequence::next() {
  Impl& m = *impl_;
  SequenceFrame f;
  f.number = m.kind == "video" ? m.video_index : m.next_number;
  if (m.last >= 0 && f.number > m.last) return std::nullopt;
  if (m.kind == "video") {
    cv::Mat img;
    if (!m.video.read(img) || img.empty()) return std::nullopt;
    f.name = "VIDEO#" + std::to_string(m.video_index++);
    f.image = gray_from_mat(img);
    return f;
  }
  if (m.kind == "pattern") {
    f.name = m.numbered(m.next_number);
    if (!fs::exists(f.name)) return std::nullopt;
  } else {
    if (m.next_file >= m.files.size()) return std::nullopt;
    f.name = m.files[m.next_file++];
  }
  ++m.next_number;
  f.image = read_gray_image(f.name);
  return f;
}

}  // namespace vgrip
