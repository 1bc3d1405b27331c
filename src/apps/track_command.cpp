#include "track_command.hpp"
#include "report_errors.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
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

#include "vgrip/calib/calib_file.hpp"
#include "vgrip/camera/camera_io.hpp"
#include "vgrip/vision/image_sequence.hpp"
#include "vgrip/vision/model_tracker.hpp"
#include "vgrip/vision/pose_file.hpp"
#include "vgrip/vision/tag_detector.hpp"
#include "vgrip/vision/tag_layout.hpp"
#include "vgrip/vision/tag_pose.hpp"

namespace vgrip::apps {

namespace {

namespace fs = std::filesystem;

struct TrackArgs {
  std::string images, camera, model, tracker_config, init_pose, tags, out;
  std::string images2, camera2, hand_eye, stereo, part_tags;
  int first = 0, last = -1;
  double tag_size = 0;
  bool klt = false, init_tags = false;
  double tag_check_px = 3;
  bool stereo_pair() const { return !images2.empty(); }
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
  int lost_run = 0;  // frames lost in a row, up to now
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

PinholeCamera camera_for(const std::string& file, const GrayImage& first) {
  PinholeCamera cam = load_camera(file);
  if (cam.width == 0 && cam.height == 0) {  // a ViSP file without the image size: the images say it
    cam.width = first.width;
    cam.height = first.height;
  }
  if (cam.width != first.width || cam.height != first.height)
    throw std::runtime_error("camera " + file + " is for " + std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                             " images, the sequence's are " + std::to_string(first.width) + "x" + std::to_string(first.height));
  cam.validate();
  return cam;
}

// Camera 2's frame beside camera 1's: the same number and size, else the pairs are not pairs.
void check_pair(const SequenceFrame& f1, const std::optional<SequenceFrame>& f2, const PinholeCamera& c2) {
  if (!f2) throw std::runtime_error("camera 2's sequence ends before frame " + std::to_string(f1.number) + " of camera 1's");
  if (f2->number != f1.number)
    throw std::runtime_error("camera 2's frame " + std::to_string(f2->number) + " (" + f2->name + ") beside camera 1's frame " +
                             std::to_string(f1.number) + ": the sequences do not pair");
  if (f2->image.width != c2.width || f2->image.height != c2.height)
    throw std::runtime_error("frame " + std::to_string(f2->number) + " (" + f2->name + ") is " + std::to_string(f2->image.width) + "x" +
                             std::to_string(f2->image.height) + ", camera 2's " + std::to_string(c2.width) + "x" + std::to_string(c2.height));
}

// The rig of a stereo run: camera 2 in camera 1 from a calib.yaml's hand-eye frames or a stereo.yaml.
Transform X_C1C2_for(const TrackArgs& a) {
  if (!a.stereo.empty()) return load_calib_frame(a.stereo, "X_C1C2");
  return load_calib_frame(a.hand_eye, "X_FC1").inverse() * load_calib_frame(a.hand_eye, "X_FC2");
}

using Clock = std::chrono::steady_clock;

// The model's edges on the camera's own image: ModelTracker draws them in the ideal (undistorted) image,
// so each is bent through the lens model, ten pieces an edge.
void draw_model(cv::Mat& overlay, const PinholeCamera& cam, const std::vector<ModelLine>& lines) {
  auto raw = [&](const Vec2& ideal) {
    const Vec2 px = cam.pixel_from_normalized(Vec2((ideal.x() - cam.intr.cx) / cam.intr.fx, (ideal.y() - cam.intr.cy) / cam.intr.fy));
    return cv::Point2d(px.x(), px.y());
  };
  for (const ModelLine& l : lines)
    for (int k = 0; k < 10; ++k)
      cv::line(overlay, raw(l.a + (l.b - l.a) * (k / 10.0)), raw(l.a + (l.b - l.a) * ((k + 1) / 10.0)), cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
}

// RMS distance, px, of the tags' detected corners from where the model's pose puts them, over the tags of
// the layout seen in one camera; nullopt when none is.
std::optional<double> tag_disagreement(const PinholeCamera& cam, const Transform& X_CW, const std::vector<TagDetection>& found,
                                       const TagLayout& layout) {
  double sum = 0;
  int n = 0;
  for (const TagDetection& d : found)
    for (const TagPlacement& t : layout.tags) {
      if (t.id != d.id) continue;
      const auto c = t.corners_W();
      for (std::size_t k = 0; k < 4; ++k) {
        const std::optional<Vec2> px = cam.project(X_CW * c[k]);
        sum += px ? (*px - d.corners[k]).squaredNorm() : 1e6;
        ++n;
      }
    }
  if (n == 0) return std::nullopt;
  return std::sqrt(sum / n);
}

// The model tracked from the initial pose or its tags, in one camera or both. With the model's tags
// (--part-tags), every tracked frame's pose is checked against the tags seen: a track that drifted off
// them (their corners over --tag-check-px from where the pose puts them), like one ViSP declares lost,
// re-starts from the tags; without tags a lost track stays lost (its frames say so). Never invented.
int run_model(const TrackArgs& a, ImageSequence& seq, std::optional<SequenceFrame> f, ImageSequence* seq2, Output& o) {
  StereoRig rig;
  rig.c1 = camera_for(a.camera, f->image);
  std::optional<SequenceFrame> f2;
  if (seq2) {
    f2 = seq2->next();
    if (!f2) throw std::runtime_error("images " + a.images2 + ": no frame to track");
    rig.c2 = camera_for(a.camera2, f2->image);
    rig.X_C1C2 = X_C1C2_for(a);
  }
  ModelTrackerConfig cfg;
  cfg.visp_settings = a.tracker_config;
  cfg.klt = a.klt;
  const std::unique_ptr<ModelTracker> owned =
      seq2 ? std::make_unique<ModelTracker>(rig, a.model, cfg) : std::make_unique<ModelTracker>(rig.c1, a.model, cfg);
  ModelTracker& tracker = *owned;
  std::optional<Transform> X_CW0;
  if (!a.init_pose.empty()) X_CW0 = load_pose_file(a.init_pose);
  std::optional<TagLayout> layout;
  std::unique_ptr<TagDetector> det1, det2;
  std::unique_ptr<TagPoseEstimator> tag_pose;
  if (!a.part_tags.empty()) {
    layout = load_tag_layout(a.part_tags);
    TagDetectorConfig dc;
    dc.family = layout->family;
    dc.quad_decimate = 2;  // the quads found on half the image, their edges refined on the whole: half the time
    det1 = std::make_unique<TagDetector>(dc);
    if (seq2) det2 = std::make_unique<TagDetector>(dc);
    BoxPartModel part;
    part.tags = layout->tags;
    tag_pose = seq2 ? std::make_unique<TagPoseEstimator>(rig, part) : std::make_unique<TagPoseEstimator>(rig.c1, part);
  }
  o.csv << "frame,status,tx,ty,tz,tux,tuy,tuz\n";
  bool started = false;
  std::optional<Transform> last_pose;
  std::size_t n = 0;
  for (; f; f = seq.next(), ++n) {
    o.check(*f);
    if (seq2) {
      if (n > 0) f2 = seq2->next();
      check_pair(*f, f2, rig.c2);
    }
    const auto t0 = Clock::now();
    auto track = [&]() -> std::optional<ModelTrack> {
      if (!tracker.tracking()) return std::nullopt;
      return seq2 ? tracker.track(f->image, f2->image, std::nullopt) : tracker.track(f->image, std::nullopt);
    };
    auto init = [&](const Transform& X) { seq2 ? tracker.init(f->image, f2->image, X) : tracker.init(f->image, X); };
    if (!started && X_CW0) init(*X_CW0), started = true;
    std::optional<ModelTrack> t = track();
    bool from_tags = false;
    std::optional<std::pair<std::vector<TagDetection>, std::vector<TagDetection>>> found;
    auto tags_seen = [&]() -> const auto& {
      if (!found) found.emplace(det1->detect(f->image), det2 ? det2->detect(f2->image) : std::vector<TagDetection>{});
      return *found;
    };
    if (t && tag_pose && a.tag_check_px > 0) {
      std::optional<double> e = tag_disagreement(rig.c1, t->X_C1W, tags_seen().first, *layout);
      if (seq2) {
        const std::optional<double> e2 = tag_disagreement(rig.c2, rig.X_C1C2.inverse() * t->X_C1W, tags_seen().second, *layout);
        if (e2 && (!e || *e2 > *e)) e = e2;
      }
      if (e && *e > a.tag_check_px) {
        std::cerr << "track: frame " << f->number << ": the tags are " << *e << " px (RMS) from the model's pose: re-started from the tags\n";
        tracker.stop();
        t.reset();
      }
    }
    if (!t && tag_pose && (started || a.init_tags)) {
      // The last pose tracked settles a planar tag's two poses when one camera sees it.
      const TagPoseResult r = tag_pose->estimate(tags_seen().first, tags_seen().second, nullptr, last_pose);
      if (r.has_pose) {
        init(r.X_C1W);
        if (started) ++o.reinits;
        started = from_tags = true;
        t = track();
      }
    }
    o.ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    cv::Mat overlay = to_bgr(f->image);
    if (t) {
      last_pose = t->X_C1W;
      ++o.tracked;
      o.csv << f->number << ",ok," << visp_pose_vector_csv(t->X_C1W) << "\n";
      draw_model(overlay, rig.c1, tracker.model_lines(t->X_C1W));
      if (from_tags) cv::putText(overlay, "from tags", cv::Point(10, 30), cv::FONT_HERSHEY_SIMPLEX, 1.0, cv::Scalar(0, 200, 255), 2);
    } else {
      if (o.lost_run == 0)
        std::cerr << "track: lost at frame " << f->number << ": " << (started ? tracker.last_error() : "no tag of the model in view") << "\n";
      ++o.lost;
      o.csv << f->number << ",lost,,,,,,\n";
      cv::putText(overlay, "lost", cv::Point(10, 30), cv::FONT_HERSHEY_SIMPLEX, 1.0, cv::Scalar(0, 0, 255), 2);
    }
    o.lost_run = t ? 0 : o.lost_run + 1;
    cv::putText(overlay, "frame " + std::to_string(f->number), cv::Point(10, overlay.rows - 10), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(255, 255, 0), 1);
    o.frame(f->image, overlay, f->number, n == 0 || n % 50 == 0);
    if ((n + 1) % 50 == 0) std::fprintf(stderr, "track: %zu frames, %d tracked, %d lost, %d re-initialised\n", n + 1, o.tracked, o.lost, o.reinits);
  }
  if (seq2 && seq2->next())
    throw std::runtime_error("camera 2's sequence has more frames than camera 1's: the sequences do not pair");
  return 0;
}

// Every tag of the family in every frame: its corners in ViSP's convention and its pose in ViSP's tag frame.
int run_tags(const TrackArgs& a, ImageSequence& seq, std::optional<SequenceFrame> f, Output& o) {
  const PinholeCamera cam = camera_for(a.camera, f->image);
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
  if (model && a.init_pose.empty() == !a.init_tags)
    throw std::invalid_argument("--model needs --init-pose (a ViSP .pos file or a 4x4 matrix) or --init-tags (with --part-tags)");
  if (a.init_tags && a.part_tags.empty()) throw std::invalid_argument("--init-tags needs --part-tags (the model's tags, YAML)");
  if (!model && (!a.part_tags.empty() || a.stereo_pair())) throw std::invalid_argument("--part-tags and --images2 go with --model");
  if (a.stereo_pair() != !a.camera2.empty()) throw std::invalid_argument("--images2 and --camera2 go together");
  if (a.stereo_pair() && a.hand_eye.empty() == a.stereo.empty())
    throw std::invalid_argument("--images2 needs the rig: --hand-eye calib.yaml (X_FC1, X_FC2) or --stereo stereo.yaml (X_C1C2)");
  for (const std::string* file : {&a.camera2, &a.hand_eye, &a.stereo, &a.part_tags})
    if (!file->empty() && !fs::exists(*file)) throw std::runtime_error(*file + ": no such file");
  if (!model && !(a.tag_size > 0)) throw std::invalid_argument("--tags needs --tag-size (m, the edge of the square its corners bound)");
  if (model && !fs::exists(a.model)) throw std::runtime_error("model " + a.model + ": no such file");
  if (!fs::exists(a.camera)) throw std::runtime_error("camera " + a.camera + ": no such file");
  ImageSequence seq(a.images, a.first, a.last);
  std::optional<SequenceFrame> f = seq.next();
  if (!f) throw std::runtime_error("images " + a.images + ": no frame to track");
  std::unique_ptr<ImageSequence> seq2;
  if (a.stereo_pair()) seq2 = std::make_unique<ImageSequence>(a.images2, a.first, a.last);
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
    run_model(a, seq, std::move(f), seq2.get(), o);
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
  c->add_option("--part-tags", a->part_tags, "the model's AprilTags (family, ids, corners in the model's frame; YAML): a lost track re-starts from them");
  c->add_flag("--init-tags", a->init_tags, "start the track from the tags of --part-tags (instead of --init-pose)");
  c->add_option("--tag-check-px", a->tag_check_px,
                "--part-tags: a pose whose tags' corners lie over this far (RMS, px) from those detected re-starts from the tags; 0: no check")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--images2", a->images2, "camera 2's sequence (frames paired with --images' by number): the model tracked in both");
  c->add_option("--camera2", a->camera2, "camera 2's file (as --camera)");
  c->add_option("--hand-eye", a->hand_eye, "--images2: calib.yaml with X_FC1 and X_FC2 (vgrip calibrate hand-eye)");
  c->add_option("--stereo", a->stereo, "--images2: stereo.yaml with X_C1C2 (vgrip calibrate stereo), instead of --hand-eye");
  c->add_option("--tags", a->tags, "AprilTag family (36h11, 25h9, 16h5, 36h10, Circle21h7, Circle49h12, Custom48h12, Standard41h12, Standard52h13)");
  c->add_option("--tag-size", a->tag_size, "m, the edge of the square the tag's corners bound")->check(CLI::PositiveNumber);
  c->add_option("--out", a->out, "output folder: poses.csv or tags.csv, report.json, overlay.mp4, frameN.png")->required();
  c->callback([a, &exit_code] { exit_code = report_errors("track", [&] { return run_track(*a); }); });
}

}  // namespace vgrip::apps
