#include "vgrip/vision/model_tracker.hpp"

#include "vgrip/vision/part_model.hpp"

#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpException.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpImage.h>
#include <visp3/mbt/vpMbGenericTracker.h>
#include <visp3/klt/vpKltOpencv.h>
#include <visp3/me/vpMe.h>

#include <array>
#include <cstdint>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <unistd.h>
#include <vector>

namespace vgrip {

namespace {

vpHomogeneousMatrix to_visp(const Transform& X) {
  vpHomogeneousMatrix M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M[r][c] = X(r, c);
  return M;
}

// ViSP's exceptions from reading a file, as vgrip's: std::runtime_error naming the file.
template <class F>
void reading(const std::string& what, const std::string& path, F&& f) {
  try {
    f();
  } catch (const vpException& e) {
    throw std::runtime_error(what + " " + path + ": " + e.getStringMessage());
  }
}

Transform from_visp(const vpHomogeneousMatrix& M) {
  Mat3 R;
  Vec3 t;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = M[r][c];
    t[r] = M[r][3];
  }
  return make_transform(nearest_rotation(R), t);
}

}  // namespace

struct ModelTracker::Impl {
  int cameras = 2;
  StereoRig rig;  // mono: c1 only
  ModelTrackerConfig cfg;
  std::unique_ptr<vpMbGenericTracker> owned;  // made with the tracker types the config asks for
  // The undistortion warp of each camera: for every pixel of the ideal image (the camera's K, no
  // distortion, no skew), the top-left source pixel (-1: outside) and bilinear weights in 1/256.
  std::array<std::vector<std::int32_t>, 2> idx;
  std::array<std::vector<std::uint8_t>, 2> wx, wy;
  std::array<vpImage<unsigned char>, 2> ideal;
  std::array<bool, 2> identity{};  // a camera without distortion or skew: the image is its ideal image
  bool tracking = false;
  std::string error;

  /// The tracker for `cameras` cameras of rig, configured, its model loaded by load_model.
  void setup(const StereoRig& rig, int cameras, const std::function<void(vpMbGenericTracker&)>& load_model,
             const ModelTrackerConfig& cfg);

  // The undistortion warp of camera k, its ideal image and ViSP's camera for it.
  void prepare(int k, vpCameraParameters& K) {
    const PinholeCamera& cam = k == 0 ? rig.c1 : rig.c2;
    K.initPersProjWithoutDistortion(cam.intr.fx, cam.intr.fy, cam.intr.cx, cam.intr.cy);
    ideal[k].resize(static_cast<unsigned>(cam.height), static_cast<unsigned>(cam.width), 0);
    identity[k] = cam.dist.is_zero() && cam.intr.skew == 0;
    if (identity[k]) return;
    const std::size_t n = static_cast<std::size_t>(cam.width) * cam.height;
    idx[k].assign(n, -1);
    wx[k].assign(n, 0);
    wy[k].assign(n, 0);
    for (int v = 0, i = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u, ++i) {
        const Vec2 px = cam.pixel_from_normalized(Vec2((u - cam.intr.cx) / cam.intr.fx, (v - cam.intr.cy) / cam.intr.fy));
        const double x0 = std::floor(px.x()), y0 = std::floor(px.y());
        if (!(x0 >= 0 && y0 >= 0 && x0 + 1 < cam.width && y0 + 1 < cam.height)) continue;
        idx[k][i] = static_cast<std::int32_t>(y0) * cam.width + static_cast<std::int32_t>(x0);
        wx[k][i] = static_cast<std::uint8_t>(std::min(255.0, std::round((px.x() - x0) * 256)));
        wy[k][i] = static_cast<std::uint8_t>(std::min(255.0, std::round((px.y() - y0) * 256)));
      }
  }

  // One tracking step (step: ViSP's setPose and track on the ideal images), then camera 1's pose (the
  // generic tracker's reference camera) kept only when its projection error says the edges sit.
  template <class Step>
  std::optional<ModelTrack> track_step(Step&& step) {
    try {
      step();
    } catch (const vpException& e) {  // ViSP's way of saying the track is lost (too few moving edges remain)
      tracking = false;
      error = std::string("lost: ") + e.what();
      return std::nullopt;
    }
    vpHomogeneousMatrix c1Mo;
    owned->getPose(c1Mo);
    ModelTrack t;
    t.X_C1W = from_visp(c1Mo);
    t.projection_error_deg = owned->getProjectionError();
    if (!t.X_C1W.matrix().allFinite() || !(t.projection_error_deg <= cfg.max_projection_error_deg)) {
      tracking = false;
      error = "lost: projection error " + std::to_string(t.projection_error_deg) + " deg";
      return std::nullopt;
    }
    return t;
  }

  void warp(int k, const GrayImage& in) {
    const PinholeCamera& cam = k == 0 ? rig.c1 : rig.c2;
    if (in.width != cam.width || in.height != cam.height || in.pixels.size() != static_cast<std::size_t>(in.width) * in.height)
      throw std::invalid_argument("model tracker: an image of " + std::to_string(in.width) + "x" + std::to_string(in.height) +
                                  " for a " + std::to_string(cam.width) + "x" + std::to_string(cam.height) + " camera");
    unsigned char* out = ideal[k].bitmap;
    const std::uint8_t* src = in.pixels.data();
    if (identity[k]) {
      std::copy(in.pixels.begin(), in.pixels.end(), out);
      return;
    }
    const std::size_t n = idx[k].size(), w = static_cast<std::size_t>(in.width);
    for (std::size_t i = 0; i < n; ++i) {
      const std::int32_t j = idx[k][i];
      if (j < 0) {
        out[i] = 0;
        continue;
      }
      const int ax = wx[k][i], ay = wy[k][i];
      const int top = src[j] * (256 - ax) + src[j + 1] * ax, bottom = src[j + w] * (256 - ax) + src[j + w + 1] * ax;
      out[i] = static_cast<unsigned char>((top * (256 - ay) + bottom * ay + 32768) >> 16);
    }
  }
};

namespace {

// The moving edges (and KLT points) as configured; faces appear at 70 deg, vanish at 80; clipped to 5 cm .. 5 m.
void configure_tracking(vpMbGenericTracker& tracker, const ModelTrackerConfig& cfg) {
  vpMe me;
  me.setMaskSize(5);
  me.setMaskNumber(180);
  me.setRange(static_cast<unsigned>(cfg.edge_range_px));
  me.setThreshold(10000);
  me.setMu1(0.5);
  me.setMu2(0.5);
  me.setSampleStep(cfg.edge_step_px);
  tracker.setMovingEdge(me);
  if (cfg.klt) {
    vpKltOpencv klt;
    klt.setMaxFeatures(300);
    klt.setWindowSize(5);
    klt.setQuality(0.015);
    klt.setMinDistance(8);
    klt.setHarrisFreeParameter(0.01);
    klt.setBlockSize(3);
    klt.setPyramidLevels(3);
    tracker.setKltOpencv(klt);
    tracker.setKltMaskBorder(5);
  }
  tracker.setAngleAppear(vpMath::rad(70));
  tracker.setAngleDisappear(vpMath::rad(80));
  tracker.setNearClippingDistance(0.05);
  tracker.setFarClippingDistance(5.0);
  tracker.setClipping(vpPolygon3D::NEAR_CLIPPING | vpPolygon3D::FAR_CLIPPING);
  if (!cfg.visp_settings.empty()) {
    if (!std::filesystem::exists(cfg.visp_settings)) throw std::runtime_error("tracker settings " + cfg.visp_settings + ": no such file");
    reading("tracker settings", cfg.visp_settings, [&] { tracker.loadConfigFile(cfg.visp_settings, false); });
  }
  tracker.setProjectionErrorComputation(true);
}

}  // namespace

namespace {

// A .cao ViSP reads, its summary (printed to std::cout even when not verbose) kept off the output.
void load_cao(vpMbGenericTracker& tracker, const std::string& cao_path) {
  std::ostringstream quiet;
  std::streambuf* out = std::cout.rdbuf(quiet.rdbuf());
  struct Restore {
    std::streambuf* out;
    ~Restore() { std::cout.rdbuf(out); }
  } restore{out};
  reading("model", cao_path, [&] { tracker.loadModel(cao_path, false); });
}

// The box's model, written once to a private temporary file (ViSP reads its models from files only).
void load_box_model(vpMbGenericTracker& tracker, const Vec3& box_size) {
  static std::atomic<int> counter{0};
  const std::filesystem::path cao = std::filesystem::temp_directory_path() /
                                    ("vgrip_box_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".cao");
  BoxPartModel box;
  box.size = box_size;
  {
    std::ofstream f(cao);
    f << box.cao();
    if (!f) throw std::runtime_error("model tracker: cannot write its model to " + cao.string());
  }
  struct Remove {
    std::filesystem::path file;
    ~Remove() {
      std::error_code ec;
      std::filesystem::remove(file, ec);
    }
  } remove{cao};
  load_cao(tracker, cao.string());
}

}  // namespace

void ModelTracker::Impl::setup(const StereoRig& r, int n, const std::function<void(vpMbGenericTracker&)>& load_model,
                               const ModelTrackerConfig& c) {
  cameras = n;
  rig = r;
  cfg = c;
  const int types = cfg.klt ? (vpMbGenericTracker::EDGE_TRACKER | vpMbGenericTracker::KLT_TRACKER) : vpMbGenericTracker::EDGE_TRACKER;
  owned = std::make_unique<vpMbGenericTracker>(static_cast<unsigned>(cameras), types);
  vpCameraParameters K[2];
  for (int k = 0; k < cameras; ++k) prepare(k, K[k]);
  configure_tracking(*owned, cfg);
  load_model(*owned);
  if (cameras == 1) {
    owned->setCameraParameters(K[0]);
    return;
  }
  owned->setCameraParameters(K[0], K[1]);
  std::map<std::string, vpHomogeneousMatrix> X;
  X["Camera1"] = vpHomogeneousMatrix();
  X["Camera2"] = to_visp(rig.X_C1C2.inverse());
  owned->setCameraTransformationMatrix(X);
}

ModelTracker::ModelTracker(const StereoRig& rig, const Vec3& box_size, const ModelTrackerConfig& cfg)
    : impl_(std::make_unique<Impl>()) {
  rig.c1.validate();
  rig.c2.validate();
  if (!(box_size.minCoeff() > 0) || !box_size.allFinite()) throw std::invalid_argument("model tracker: the box needs a positive size");
  impl_->setup(rig, 2, [&](vpMbGenericTracker& t) { load_box_model(t, box_size); }, cfg);
}

ModelTracker::ModelTracker(const StereoRig& rig, const std::string& cao_path, const ModelTrackerConfig& cfg)
    : impl_(std::make_unique<Impl>()) {
  rig.c1.validate();
  rig.c2.validate();
  if (!rig.X_C1C2.matrix().allFinite()) throw std::invalid_argument("model tracker: X_C1C2 is not finite");
  if (!std::filesystem::exists(cao_path)) throw std::runtime_error("model " + cao_path + ": no such file");
  impl_->setup(rig, 2, [&](vpMbGenericTracker& t) { load_cao(t, cao_path); }, cfg);
}

ModelTracker::ModelTracker(const PinholeCamera& cam, const std::string& cao_path, const ModelTrackerConfig& cfg)
    : impl_(std::make_unique<Impl>()) {
  cam.validate();
  if (!std::filesystem::exists(cao_path)) throw std::runtime_error("model " + cao_path + ": no such file");
  StereoRig rig;
  rig.c1 = cam;
  impl_->setup(rig, 1, [&](vpMbGenericTracker& t) { load_cao(t, cao_path); }, cfg);
}

ModelTracker::~ModelTracker() = default;

void ModelTracker::init(const GrayImage& c1, const GrayImage& c2, const Transform& X_C1W) {
  Impl& m = *impl_;
  if (m.cameras != 2) throw std::logic_error("model tracker: a stereo pair for a tracker of one camera");
  m.warp(0, c1);
  m.warp(1, c2);
  m.owned->initFromPose(m.ideal[0], m.ideal[1], to_visp(X_C1W), to_visp(m.rig.X_C1C2.inverse() * X_C1W));
  m.tracking = true;
  m.error.clear();
}

std::optional<ModelTrack> ModelTracker::track(const GrayImage& c1, const GrayImage& c2, const std::optional<Transform>& seed) {
  Impl& m = *impl_;
  if (m.cameras != 2) throw std::logic_error("model tracker: a stereo pair for a tracker of one camera");
  if (!m.tracking) {
    m.error = "not tracking: init() from a tag pose first";
    return std::nullopt;
  }
  m.warp(0, c1);  // a wrong image is the caller's mistake: it throws std::invalid_argument
  m.warp(1, c2);
  return m.track_step([&] {
    if (seed) m.owned->setPose(m.ideal[0], m.ideal[1], to_visp(*seed), to_visp(m.rig.X_C1C2.inverse() * *seed));
    m.owned->track(m.ideal[0], m.ideal[1]);
  });
}

void ModelTracker::init(const GrayImage& c1, const Transform& X_C1W) {
  Impl& m = *impl_;
  if (m.cameras != 1) throw std::logic_error("model tracker: one image for a stereo tracker");
  m.warp(0, c1);
  m.owned->initFromPose(m.ideal[0], to_visp(X_C1W));
  m.tracking = true;
  m.error.clear();
}

std::optional<ModelTrack> ModelTracker::track(const GrayImage& c1, const std::optional<Transform>& seed) {
  Impl& m = *impl_;
  if (m.cameras != 1) throw std::logic_error("model tracker: one image for a stereo tracker");
  if (!m.tracking) {
    m.error = "not tracking: init() from a pose first";
    return std::nullopt;
  }
  m.warp(0, c1);
  return m.track_step([&] {
    if (seed) m.owned->setPose(m.ideal[0], to_visp(*seed));
    m.owned->track(m.ideal[0]);
  });
}

std::vector<ModelLine> ModelTracker::model_lines(const Transform& X_C1W) const {
  const Impl& m = *impl_;
  vpCameraParameters K;
  K.initPersProjWithoutDistortion(m.rig.c1.intr.fx, m.rig.c1.intr.fy, m.rig.c1.intr.cx, m.rig.c1.intr.cy);
  std::vector<ModelLine> out;
  // ViSP: per primitive {0 (a line), i1, j1, i2, j2} in rows and columns; circles and cylinders not drawn.
  for (const std::vector<double>& l :
       m.owned->getModelForDisplay(static_cast<unsigned>(m.rig.c1.width), static_cast<unsigned>(m.rig.c1.height), to_visp(X_C1W), K))
    if (l.size() >= 5 && l[0] == 0) out.push_back({Vec2(l[2], l[1]), Vec2(l[4], l[3])});
  return out;
}

void ModelTracker::stop() { impl_->tracking = false; }
bool ModelTracker::tracking() const { return impl_->tracking; }
const std::string& ModelTracker::last_error() const { return impl_->error; }

}  // namespace vgrip
