#include "track_command.hpp"
#include "report_errors.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <unistd.h>

#include "vgrip/camera/camera_io.hpp"
#include "vgrip/vision/image_sequence.hpp"
#include "vgrip/vision/model_tracker.hpp"
#include "vgrip/vision/pose_file.hpp"
#include "vgrip/vision/tag_detector.hpp"

namespace vgrip::apps {

namespace {

namespace fs = std::filesystem;

struct TrackArgs {
  std::string images, camera, model, tracker_config, init_pose, tags, out;
  int first = 0, last = -1;
  double tag_size = 0;
  bool klt = false;
};

cv::Mat to_bgr(const GrayImage& g) {
  cv::Mat m(g.height, g.width, CV_8UC1, const_cast<std::uint8_t*>(g.pixels.data()));
  cv::Mat out;
  cv::cvtColor(m, out, cv::COLOR_GRAY2BGR);
  return out;
}

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

// What one run leaves: rows of the CSV, overlays (kept in memory until the end: nothing is written
// half when a frame turns out bad), the video written to a temporary name.
struct Output {
  std::ostringstream csv;
  std::vector<std::pair<int, cv::Mat>> pictures;  // frame, overlay
  cv::VideoWriter video;
  fs::path video_tmp;
  std::vector<double> ms;
  int frames = 0, tracked = 0, lost = 0, reinits = 0;
  int width = 0, height = 0;

  /// Before a frame is used: every frame the size of the first.
  void check(const SequenceFrame& f) {
    if (frames == 0 && width == 0) {
      width = f.image.width;
      height = f.image.height;
    } else if (f.image.width != width || f.image.height != height) {
      throw std::runtime_error("frame " + std::to_string(f.number) + " (" + f.name + ") is " + std::to_string(f.image.width) + "x" +
                               std::to_string(f.image.height) + ", the sequence " + std::to_string(width) + "x" + std::to_string(height));
    }
  }
  void frame(const GrayImage& img, cv::Mat overlay, int number, bool picture) {
    ++frames;
    if (!video.isOpened() && !video_tmp.empty())
      video.open(video_tmp.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 15.0, cv::Size(img.width, img.height));
    if (video.isOpened()) video.write(overlay);
    if (picture) pictures.emplace_back(number, overlay);
  }
};

void finish(const TrackArgs& a, Output& o, const std::string& csv_name) {
  fs::create_directories(a.out);
  {
    std::ofstream f(fs::path(a.out) / csv_name);
    f << o.csv.str();
    if (!f) throw std::runtime_error("cannot write " + (fs::path(a.out) / csv_name).string());
  }
  for (const auto& [n, img] : o.pictures) cv::imwrite((fs::path(a.out) / ("frame" + std::to_string(n) + ".png")).string(), img);
  if (o.video.isOpened()) {
    o.video.release();
    fs::rename(o.video_tmp, fs::path(a.out) / "overlay.mp4");
  }
  nlohmann::ordered_json j;
  j["frames"] = o.frames;
  j["tracked"] = o.tracked;
  j["lost"] = o.lost;
  j["reinits"] = o.reinits;
  j["ms_per_frame"] = {{"median", quantile(o.ms, 0.5)}, {"p95", quantile(o.ms, 0.95)}};
  std::ofstream f(fs::path(a.out) / "report.json");
  f << j.dump(2) << "\n";
  std::printf("track: %d frames, %d tracked, %d lost, %d re-initialised; %.2f ms a frame (median), %.2f ms p95; output in %s\n", o.frames,
              o.tracked, o.lost, o.reinits, quantile(o.ms, 0.5), quantile(o.ms, 0.95), a.out.c_str());
}

PinholeCamera camera_for(const TrackArgs& a, const GrayImage& first) {
  PinholeCamera cam = load_camera(a.camera);
  if (cam.width == 0 && cam.height == 0) {  // a ViSP file without the image size: the images say it
    cam.width = first.width;
    cam.height = first.height;
  }
  if (cam.width != first.width || cam.height != first.height)
    throw std::runtime_error("camera " + a.camera + " is for " + std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                             " images, the sequence's are " + std::to_string(first.width) + "x" + std::to_string(first.height));
  cam.validate();
  return cam;
}

using Clock = std::chrono::steady_clock;

// The model tracked from the initial pose; a lost track stays lost (its frames say so), never invented.
int run_model(const TrackArgs& a, ImageSequence& seq, std::optional<SequenceFrame> f, Output& o) {
  const PinholeCamera cam = camera_for(a, f->image);
  ModelTrackerConfig cfg;
  cfg.visp_settings = a.tracker_config;
  cfg.klt = a.klt;
  ModelTracker tracker(cam, a.model, cfg);
  const Transform X_CW0 = load_pose_file(a.init_pose);
  o.csv << "frame,status,tx,ty,tz,tux,tuy,tuz\n";
  bool started = false;
  std::size_t n = 0;
  for (; f; f = seq.next(), ++n) {
    o.check(*f);
    const auto t0 = Clock::now();
    if (!started) tracker.init(f->image, X_CW0), started = true;
    const std::optional<ModelTrack> t = tracker.tracking() ? tracker.track(f->image, std::nullopt) : std::nullopt;
    o.ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    cv::Mat overlay = to_bgr(f->image);
    if (t) {
      ++o.tracked;
      o.csv << f->number << ",ok," << visp_pose_vector_csv(t->X_C1W) << "\n";
      for (const ModelLine& l : tracker.model_lines(t->X_C1W))
        cv::line(overlay, cv::Point2d(l.a.x(), l.a.y()), cv::Point2d(l.b.x(), l.b.y()), cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
    } else {
      if (o.lost == 0) std::cerr << "track: lost at frame " << f->number << ": " << tracker.last_error() << "\n";
      ++o.lost;
      o.csv << f->number << ",lost,,,,,,\n";
      cv::putText(overlay, "lost", cv::Point(10, 30), cv::FONT_HERSHEY_SIMPLEX, 1.0, cv::Scalar(0, 0, 255), 2);
    }
    cv::putText(overlay, "frame " + std::to_string(f->number), cv::Point(10, overlay.rows - 10), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(255, 255, 0), 1);
    o.frame(f->image, overlay, f->number, n == 0 || n % 50 == 0);
    if ((n + 1) % 50 == 0) std::fprintf(stderr, "track: %zu frames, %d tracked, %d lost\n", n + 1, o.tracked, o.lost);
  }
  return 0;
}

// Every tag of the family in every frame: its corners in ViSP's convention and its pose in ViSP's tag frame.
int run_tags(const TrackArgs& a, ImageSequence& seq, std::optional<SequenceFrame> f, Output& o) {
  const PinholeCamera cam = camera_for(a, f->image);
  TagDetectorConfig cfg;
  cfg.family = parse_tag_family(a.tags);
  TagDetector det(cfg);
  o.csv << "frame,id,u0,v0,u1,v1,u2,v2,u3,v3,tx,ty,tz,tux,tuy,tuz\n";
  std::size_t n = 0;
  char buf[64];
  for (; f; f = seq.next(), ++n) {
    o.check(*f);
    const auto t0 = Clock::now();
    const std::vector<TagDetection> d = det.detect(f->image);
    std::vector<Transform> poses;
    for (const TagDetection& t : d) poses.push_back(tag_pose_visp_frame(t, cam, a.tag_size));
    o.ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    cv::Mat overlay = to_bgr(f->image);
    for (std::size_t i = 0; i < d.size(); ++i) {
      o.csv << f->number << "," << d[i].id;
      for (const Vec2& c : visp_corners(d[i])) {
        std::snprintf(buf, sizeof buf, ",%.4f,%.4f", c.x(), c.y());
        o.csv << buf;
      }
      o.csv << "," << visp_pose_vector_csv(poses[i]) << "\n";
      for (int k = 0; k < 4; ++k)
        cv::line(overlay, cv::Point2d(d[i].corners[k].x(), d[i].corners[k].y()),
                 cv::Point2d(d[i].corners[(k + 1) % 4].x(), d[i].corners[(k + 1) % 4].y()), cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
      cv::putText(overlay, std::to_string(d[i].id), cv::Point2d(d[i].corners[0].x(), d[i].corners[0].y()), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                  cv::Scalar(0, 0, 255), 1);
    }
    (d.empty() ? o.lost : o.tracked) += 1;
    o.frame(f->image, overlay, f->number, n == 0 || n % 50 == 0);
  }
  return 0;
}

int run_track(const TrackArgs& a) {
  const bool model = !a.model.empty();
  if (model == !a.tags.empty()) throw std::invalid_argument("either --model (with --init-pose) or --tags (with --tag-size)");
  if (model && a.init_pose.empty()) throw std::invalid_argument("--model needs --init-pose (a ViSP .pos file or a 4x4 matrix)");
  if (!model && !(a.tag_size > 0)) throw std::invalid_argument("--tags needs --tag-size (m, the edge of the square its corners bound)");
  if (model && !fs::exists(a.model)) throw std::runtime_error("model " + a.model + ": no such file");
  if (!fs::exists(a.camera)) throw std::runtime_error("camera " + a.camera + ": no such file");
  ImageSequence seq(a.images, a.first, a.last);
  std::optional<SequenceFrame> f = seq.next();
  if (!f) throw std::runtime_error("images " + a.images + ": no frame to track");
  Output o;
  o.video_tmp = fs::temp_directory_path() / ("vgrip-track-" + std::to_string(::getpid()) + ".mp4");
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      std::error_code ec;
      fs::remove(p, ec);
    }
  } cleanup{o.video_tmp};
  std::cerr << "track: " << seq.kind() << " " << a.images << ", " << (model ? "model " + a.model : "tags " + a.tags) << "\n";
  if (model)
    run_model(a, seq, std::move(f), o);
  else
    run_tags(a, seq, std::move(f), o);
  finish(a, o, model ? "poses.csv" : "tags.csv");
  return o.lost == 0 ? 0 : 3;
}

}  // namespace

void add_track_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<TrackArgs>();
  CLI::App* c = app.add_subcommand("track", "Track a part (a ViSP .cao model) or AprilTags through a recorded image sequence");
  c->add_option("--images", a->images, "a printf pattern (DIR/image%04d.pgm), a folder, a glob or a video file")->required();
  c->add_option("--first", a->first, "first frame (pattern: its number; else its index)")->check(CLI::NonNegativeNumber);
  c->add_option("--last", a->last, "last frame (default: to the end)")->check(CLI::NonNegativeNumber);
  c->add_option("--camera,--camera1", a->camera, "camera file: OpenCV or ROS YAML, ViSP camera XML, or a ViSP tracker XML's <camera>")
      ->required();
  c->add_option("--model", a->model, "the part's model, ViSP .cao (metres)");
  c->add_option("--tracker-config", a->tracker_config, "ViSP tracker settings XML (moving edges, KLT, faces, clipping); default vgrip's");
  c->add_option("--init-pose", a->init_pose, "the model's pose in the first frame: ViSP .pos (t m, theta-u rad) or a 4x4 row-major matrix");
  c->add_flag("--model-klt", a->klt, "KLT points on the faces as well as the moving edges");
  c->add_option("--tags", a->tags, "AprilTag family (36h11, 25h9, 16h5, 36h10, Circle21h7, Circle49h12, Custom48h12, Standard41h12, Standard52h13)");
  c->add_option("--tag-size", a->tag_size, "m, the edge of the square the tag's corners bound")->check(CLI::PositiveNumber);
  c->add_option("--out", a->out, "output folder: poses.csv or tags.csv, report.json, overlay.mp4, frameN.png")->required();
  c->callback([a, &exit_code] { exit_code = report_errors("track", [&] { return run_track(*a); }); });
}

}  // namespace vgrip::apps
