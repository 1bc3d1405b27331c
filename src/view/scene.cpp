#include "vgrip/view/scene.hpp"

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>
#include <array>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>

#include "vgrip/geometry/rotation.hpp"

#include "vgrip/msgs/convert.hpp"
#include "vgrip/msgs/wire.hpp"
#include "page_json.hpp"
#include "vgrip/msgs/cell.hpp"

namespace vgrip::view {

namespace {

using nlohmann::json;

const char* phase_name(int p) {
  switch (p) {
    case grip_status_t::PHASE_SEARCH: return "SEARCH";
    case grip_status_t::PHASE_TRACK: return "TRACK";
    case grip_status_t::PHASE_GRIP: return "GRIP";
    case grip_status_t::PHASE_LIFT: return "LIFT";
    case grip_status_t::PHASE_PLACE: return "PLACE";
    case grip_status_t::PHASE_HOLD: return "HOLD";
    default: return "?";
  }
}

struct Arm {
  std::int64_t stamp;
  std::int64_t utime;
  Joints q;
  double opening;
  bool closed, holding;
  int mode;
};
struct Tracked {
  std::int64_t stamp;
  std::int64_t utime;
  bool has_pose;
  int status;
  Transform X_RW;
  Eigen::Matrix3d cov_p_R;  ///< the position's covariance in R
  double quality, processing_ms;
  int features;
};
struct Grip {
  std::int64_t stamp;
  std::int64_t utime;
  int phase;
  Transform X_RW_pred, X_GpGb;
  double pos_err_m, rot_err_rad, horizon_s;
  std::string message;
  std::vector<Vec3> path;
  double path_dt_s;
};
struct Health {
  std::int64_t stamp;
  std::int64_t utime, received, rejected, late;
  std::string last_error;
  std::map<std::string, std::int64_t> reasons;
};
struct Picture {
  std::int64_t stamp, utime;
  int width, height;
  std::vector<std::uint8_t> gray;
};

constexpr std::int64_t kPictureBucketUs = 100000;  // at most 10 pictures a second per camera
constexpr int kPictureWidth = 160;

// The image shrunk by an integer factor to at most kPictureWidth wide (box filter), as gray.
std::optional<Picture> picture(const image_t& m, std::int64_t stamp) {
  const int ch = m.pixel_format == image_t::PIXEL_RGB8 ? 3 : 1;
  const int f = std::max(1, (m.width + kPictureWidth - 1) / kPictureWidth);
  Picture p{stamp, m.utime, m.width / f, m.height / f, {}};
  if (p.width < 1 || p.height < 1) return std::nullopt;
  p.gray.resize(static_cast<std::size_t>(p.width) * p.height);
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x) {
      int sum = 0;
      for (int dy = 0; dy < f; ++dy)
        for (int dx = 0; dx < f; ++dx) {
          const std::uint8_t* px = m.data.data() + static_cast<std::size_t>(y * f + dy) * m.stride + static_cast<std::size_t>(x * f + dx) * ch;
          sum += ch == 3 ? (px[0] * 77 + px[1] * 150 + px[2] * 29) >> 8 : px[0];
        }
      p.gray[static_cast<std::size_t>(y) * p.width + x] = static_cast<std::uint8_t>(sum / (f * f));
    }
  return p;
}

std::string base64(const std::vector<std::uint8_t>& b) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((b.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < b.size(); i += 3) {
    const std::uint32_t v = (static_cast<std::uint32_t>(b[i]) << 16) | (i + 1 < b.size() ? b[i + 1] << 8 : 0) | (i + 2 < b.size() ? b[i + 2] : 0);
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < b.size() ? k[(v >> 6) & 63] : '=';
    out += i + 2 < b.size() ? k[v & 63] : '=';
  }
  return out;
}

struct Belt {
  std::int64_t stamp;
  std::int64_t utime;
  double travel_m;
  Vec3 direction_R;
};
struct Command {
  std::int64_t stamp;
  std::int64_t utime, features_utime, features_seq;
  int mode;
};
// The first command computed from a measurement: its exposure-to-command time on the bus's clock.
struct Latency {
  std::int64_t stamp;
  std::int64_t features_seq;
  double ms;
};
struct TruthFrame {
  std::int64_t stamp;
  std::int64_t utime;
  std::map<int, Transform> parts;
};

constexpr std::int64_t kTruthHistoryUs = 500000;  // the truths kept behind the newest (the cameras' rate: 15 at 30 Hz)
constexpr std::int64_t kTruthCarryUs = 100000;    // a truth carried on this far at most
constexpr std::int64_t kClosingWaitUs = 500000;   // a closing waits this long (arm time) for the truth after it
constexpr std::size_t kMaxGrasps = 1000;
constexpr std::size_t kGraspsPerFrame = 100;

// a + s (b - a) on SE(3) (s > 1 carries the motion from a to b on).
Transform blend(const Transform& a, const Transform& b, double s) {
  Transform X = Transform::Identity();
  X.linear() = a.linear() * rotation_exp(s * rotation_log(a.linear().transpose() * b.linear()));
  X.translation() = a.translation() + s * (b.translation() - a.translation());
  return X;
}

// The twin of the taught grip nearest the TCP: X_RW * Rz(2 pi k / symmetry) * X_WGa.
void score(GraspScore& g, const Transform& X_RG, const Transform& X_RW, const Transform& X_WGa, int symmetry) {
  g.error_deg = 1e9;
  for (int k = 0; k < std::max(1, symmetry); ++k) {
    const Transform X = X_RW * make_transform(rotation_exp(Vec3(0, 0, 2 * M_PI * k / std::max(1, symmetry))), Vec3::Zero()) * X_WGa;
    const double deg = rotation_distance(X_RG.linear(), X.linear()) * 180 / M_PI;
    if (deg < g.error_deg) {
      g.error_deg = deg;
      g.error_mm = (X_RG.translation() - X.translation()).norm() * 1e3;
    }
  }
}

}  // namespace

struct Scene::Impl {
  CellView files;                   // from the cell's files (or the defaults)
  std::optional<CellView> bus;      // the newest cell_t, which wins while the scene holds one
  std::int64_t bus_stamp = 0, revision = 0;
  msgs::BusAuth auth;
  msgs::Channels ch;
  ArmModel model;
  std::optional<Arm> arm;
  std::optional<Tracked> tracked;
  std::optional<Grip> grip;
  std::optional<Belt> belt;
  std::map<int, Transform> truth;
  std::int64_t truth_utime = 0, truth_stamp = 0;
  std::deque<TruthFrame> truth_hist;  // oldest first: the last kTruthHistoryUs of truth
  std::optional<Command> command;
  std::optional<Latency> latency;
  std::vector<GraspScore> grasps;
  std::optional<std::vector<GraspScore>> history;
  std::optional<GraspScore> closing;  // the jaws shut, waiting for the truth after the closing
  bool shut = false;                  // the jaws stayed shut since the last closing scored
  std::int64_t newest_stamp = std::numeric_limits<std::int64_t>::min();
  std::map<std::string, Health> health;
  std::array<std::optional<Picture>, 2> pictures;
  std::int64_t picture_bucket = std::numeric_limits<std::int64_t>::min(), picture_revision = 0;
  void drop_pictures() {
    if (!pictures[0] && !pictures[1]) return;
    pictures = {};
    picture_bucket = std::numeric_limits<std::int64_t>::min();
    ++picture_revision;
  }
  std::int64_t taken = 0;
  std::map<std::string, std::int64_t> refused;

  Impl(CellView c, msgs::BusAuth a, msgs::Channels h) : files(std::move(c)), auth(std::move(a)), ch(std::move(h)), model(files.arm) {}
  const CellView& cell() const { return bus ? *bus : files; }
  void set_bus(std::optional<CellView> c) {
    if (c.has_value() == bus.has_value() && (!c || *c == *bus)) return;
    bus = std::move(c);
    model = ArmModel(cell().arm);
    ++revision;
  }

  template <class T>
  bool open(const std::string& channel, const void* data, int size, T& out) {
    int n = 0;
    std::string why;
    const msgs::Reject r = auth.open(channel, data, size, &n, &why);
    if (r != msgs::Reject::None) {
      ++refused[std::string(msgs::to_string(r)) + " on " + channel];
      return false;
    }
    if (msgs::decode(data, n, out, {}, &why) != msgs::Reject::None) {
      ++refused[why];
      return false;
    }
    ++taken;
    return true;
  }

  Transform X_RF() const { return model.forward(arm->q); }

  /// The true pose of part `id` at utime u: between the truths around it, or carried on from the last two
  /// before it (at most kTruthCarryUs; `before_only` always so).
  std::optional<Transform> truth_at(int id, std::int64_t u, bool before_only = false) const {
    const TruthFrame *b1 = nullptr, *b2 = nullptr, *a = nullptr;
    for (const TruthFrame& f : truth_hist) {
      if (!f.parts.count(id)) continue;
      if (f.utime <= u) b2 = b1, b1 = &f;
      else if (!a) a = &f;
    }
    if (b1 && b1->utime == u) return b1->parts.at(id);
    if (b1 && a && !before_only) return blend(b1->parts.at(id), a->parts.at(id), double(u - b1->utime) / double(a->utime - b1->utime));
    if (b1 && b2 && u - b1->utime <= kTruthCarryUs)
      return blend(b2->parts.at(id), b1->parts.at(id), double(u - b2->utime) / double(b1->utime - b2->utime));
    return std::nullopt;
  }
  /// The true part nearest p in the newest truth at or before u (else the oldest kept); -1 without truth.
  int nearest_part(const Vec3& p, std::int64_t u) const {
    const TruthFrame* f = nullptr;
    for (const TruthFrame& t : truth_hist)
      if (!f || t.utime <= u) f = &t;
    int id = -1;
    double best = 1e18;
    if (f)
      for (const auto& [i, X] : f->parts)
        if ((X.translation() - p).norm() < best) best = (X.translation() - p).norm(), id = i;
    return id;
  }
  void finish_closing(bool with_truth) {
    GraspScore g = *closing;
    closing.reset();
    const Transform X_RG = closing_X_RF * cell().X_FG;
    g.part = nearest_part(X_RG.translation(), g.utime);
    if (with_truth && g.part >= 0 && cell().X_WGa)
      if (const std::optional<Transform> X_RW = truth_at(g.part, g.utime, true)) score(g, X_RG, *X_RW, *cell().X_WGa, cell().symmetry);
    if (grasps.size() >= kMaxGrasps) grasps.erase(grasps.begin());
    grasps.push_back(g);
  }
  Transform closing_X_RF = Transform::Identity();  ///< the flange the arm reported at the closing
};

Scene::Scene(CellView cell, msgs::BusAuth auth, msgs::Channels channels)
    : d_(std::make_unique<Impl>(std::move(cell), std::move(auth), std::move(channels))) {}
Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

void Scene::clear() {
  d_->set_bus(std::nullopt);
  d_->truth_hist.clear();
  d_->command.reset();
  d_->latency.reset();
  d_->grasps.clear();
  d_->closing.reset();
  d_->shut = false;
  d_->newest_stamp = std::numeric_limits<std::int64_t>::min();
  d_->drop_pictures();
  d_->arm.reset();
  d_->tracked.reset();
  d_->grip.reset();
  d_->belt.reset();
  d_->truth.clear();
  d_->truth_utime = 0;
  d_->health.clear();
}

bool Scene::take(const std::string& channel, const void* data, int size, std::int64_t stamp) {
  const bool changed = take_one(channel, data, size, stamp);
  if (changed) d_->newest_stamp = std::max(d_->newest_stamp, stamp);
  return changed;
}

bool Scene::take_one(const std::string& channel, const void* data, int size, std::int64_t stamp) {
  Impl& d = *d_;
  if (channel == d.ch.arm_status()) {
    arm_status_t m;
    if (!d.open(channel, data, size, m)) return false;
    Joints q;
    for (int i = 0; i < 6; ++i) q[i] = m.q[i];
    const bool closed = m.gripper_closed != 0, holding = m.holding_part != 0;
    // A closing of the jaws: scored once the truth after it is in (or given up on after kClosingWaitUs).
    if (d.closing && m.utime - d.closing->utime > kClosingWaitUs) d.finish_closing(false);
    if (d.arm && !d.arm->closed && closed) {
      if (d.closing) d.finish_closing(false);
      d.closing = GraspScore{stamp, m.utime};
      d.closing_X_RF = msgs::from_lcm(m.X_RF, "X_RF");
      d.shut = true;
    }
    if (!closed) d.shut = false;
    if (d.shut && holding) {
      if (d.closing) d.closing->held = true;
      else if (!d.grasps.empty()) d.grasps.back().held = true;
    }
    d.arm = Arm{stamp, m.utime, q, m.gripper_opening_m, closed, holding, m.mode};
    return true;
  }
  if (channel == d.ch.arm_command()) {
    arm_command_t m;
    if (!d.open(channel, data, size, m)) return false;
    // Commands go on from one measurement until the next (and all through the blind approach): the first
    // of each measurement is its exposure-to-command time.
    if (m.features_seq >= 0 && m.features_utime > 0 && (!d.command || m.features_seq != d.command->features_seq))
      d.latency = Latency{stamp, m.features_seq, 1e-3 * static_cast<double>(m.utime - m.features_utime)};
    d.command = Command{stamp, m.utime, m.features_utime, m.features_seq, m.mode};
    return true;
  }
  if (channel == d.ch.features()) {
    features_t m;
    if (!d.open(channel, data, size, m)) return false;
    // Several part instances in one pair (one message each, the oldest track first): the first is shown.
    if (d.tracked && d.tracked->has_pose && d.tracked->utime == m.utime) return true;
    Tracked t{stamp, m.utime, m.has_pose != 0, m.status, Transform::Identity(), Eigen::Matrix3d::Zero(), m.quality, m.processing_ms,
              m.num_features};
    if (t.has_pose && !d.cell().cameras.empty()) {
      const Transform X_RC1 = msgs::from_lcm(m.X_RF, "X_RF") * d.cell().cameras[0].X_FC;
      t.X_RW = X_RC1 * msgs::from_lcm(m.X_C1W, "X_C1W");
      // cov_X_C1W is of a right perturbation (v, w) of X_C1W, so the position moves by R_C1W * v: in R its
      // covariance is R_RW * cov_v * R_RW^T.
      Eigen::Matrix3d cov_v;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) cov_v(r, c) = m.cov_X_C1W[r * 6 + c];
      const Eigen::Matrix3d R_RW = t.X_RW.linear();
      t.cov_p_R = R_RW * cov_v * R_RW.transpose();
    } else {
      t.has_pose = false;
    }
    d.tracked = t;
    return true;
  }
  if (channel == d.ch.grip_status()) {
    grip_status_t m;
    if (!d.open(channel, data, size, m)) return false;
    d.grip = Grip{stamp, m.utime, m.phase, msgs::from_lcm(m.X_RW_pred, "X_RW_pred"), msgs::from_lcm(m.X_GpGb, "X_GpGb"), m.pos_err_m,
                  m.rot_err_rad, m.horizon_s, m.message, {}, m.path_dt_s};
    for (const auto& p : m.path_p_R) d.grip->path.emplace_back(p[0], p[1], p[2]);
    return true;
  }
  if (channel == d.ch.sim_truth()) {
    sim_truth_t m;
    if (!d.open(channel, data, size, m)) return false;
    d.truth.clear();
    for (int i = 0; i < m.num_parts; ++i) d.truth[m.part_ids[i]] = msgs::from_lcm(m.X_RW[i].data(), "X_RW");
    d.truth_utime = m.utime;
    d.truth_stamp = stamp;
    if (!d.truth_hist.empty() && m.utime < d.truth_hist.back().utime) d.truth_hist.clear();  // time went back: a new run
    if (!d.truth_hist.empty() && m.utime == d.truth_hist.back().utime) d.truth_hist.pop_back();  // the same again
    d.truth_hist.push_back({stamp, m.utime, d.truth});
    while (d.truth_hist.front().utime < m.utime - kTruthHistoryUs) d.truth_hist.pop_front();
    if (d.closing && m.utime >= d.closing->utime) d.finish_closing(true);
    return true;
  }
  if (channel == d.ch.conveyor()) {
    conveyor_t m;
    if (!d.open(channel, data, size, m)) return false;
    d.belt = Belt{stamp, m.utime, static_cast<double>(m.position_counts) / m.counts_per_m,
                  Vec3(m.direction_R[0], m.direction_R[1], m.direction_R[2])};
    return true;
  }
  if (channel == d.ch.stereo()) {
    // The first pair of every 0.1 s of stamps (a grid, so a seek and a play pick the same one), shrunk.
    const std::int64_t bucket = stamp >= 0 ? stamp / kPictureBucketUs : -((-stamp + kPictureBucketUs - 1) / kPictureBucketUs);
    if (bucket == d.picture_bucket) return false;
    stereo_image_t m;
    if (!d.open(channel, data, size, m)) return false;
    d.picture_bucket = bucket;
    d.pictures = {picture(m.c1, stamp), picture(m.c2, stamp)};
    ++d.picture_revision;
    return true;
  }
  if (channel == d.ch.cell()) {
    cell_t m;
    if (!d.open(channel, data, size, m)) return false;
    d.set_bus(msgs::from_lcm(m));
    d.bus_stamp = stamp;
    return true;
  }
  if (channel == d.ch.health()) {
    health_t m;
    if (!d.open(channel, data, size, m)) return false;
    Health h{stamp, m.utime, m.received, m.rejected, m.late, m.last_error, {}};
    for (int i = 0; i < m.num_reasons; ++i) h.reasons[m.reasons[i]] = m.reason_counts[i];
    d.health[m.node] = std::move(h);
    return true;
  }
  return false;
}

void Scene::forget_before(std::int64_t stamp) {
  Impl& d = *d_;
  if (d.arm && d.arm->stamp < stamp) d.arm.reset();
  if (d.tracked && d.tracked->stamp < stamp) d.tracked.reset();
  if (d.grip && d.grip->stamp < stamp) d.grip.reset();
  if (d.belt && d.belt->stamp < stamp) d.belt.reset();
  if (!d.truth.empty() && d.truth_stamp < stamp) d.truth.clear();
  while (!d.truth_hist.empty() && d.truth_hist.front().stamp < stamp) d.truth_hist.pop_front();
  if (d.command && d.command->stamp < stamp) d.command.reset();
  if (d.latency && d.latency->stamp < stamp) d.latency.reset();
  if (d.bus && d.bus_stamp < stamp) d.set_bus(std::nullopt);
  if ((d.pictures[0] && d.pictures[0]->stamp < stamp) || (d.pictures[1] && d.pictures[1]->stamp < stamp)) d.drop_pictures();
  for (auto it = d.health.begin(); it != d.health.end();) it = it->second.stamp < stamp ? d.health.erase(it) : std::next(it);
}

const std::vector<GraspScore>& Scene::grasps() const { return d_->grasps; }
void Scene::set_grasp_history(std::vector<GraspScore> history) { d_->history = std::move(history); }

const CellView& Scene::cell() const { return d_->cell(); }
bool Scene::cell_from_bus() const { return d_->bus.has_value(); }
std::int64_t Scene::cell_revision() const { return d_->revision; }

std::int64_t Scene::picture_revision() const { return d_->picture_revision; }

std::vector<std::string> Scene::pictures_json() const {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < d_->pictures.size(); ++i) {
    const auto& p = d_->pictures[i];
    if (!p) continue;
    out.push_back(json{{"type", "image"}, {"camera", i}, {"utime", p->utime}, {"width", p->width}, {"height", p->height},
                       {"gray_b64", base64(p->gray)}}
                      .dump());
  }
  return out;
}

bool Scene::holding() const { return d_->arm && d_->arm->holding; }

bool Scene::has_arm() const { return d_->arm.has_value(); }

std::vector<Vec3> Scene::arm_points() const {
  if (!d_->arm) return {};
  const std::array<Transform, 7> f = d_->model.link_frames(d_->arm->q);
  std::vector<Vec3> p{Vec3::Zero()};
  for (const Transform& X : f) p.push_back(X.translation());
  p.push_back((f[6] * d_->cell().X_FG).translation());
  return p;
}

std::optional<Transform> Scene::tracked_X_RW() const {
  if (!d_->tracked || !d_->tracked->has_pose) return std::nullopt;
  return d_->tracked->X_RW;
}

std::map<int, Transform> Scene::truth_parts() const { return d_->truth; }
std::int64_t Scene::taken() const { return d_->taken; }
const std::map<std::string, std::int64_t>& Scene::refused() const { return d_->refused; }
std::int64_t Scene::newest_utime() const {
  const Impl& d = *d_;
  std::int64_t u = d.truth.empty() ? 0 : d.truth_utime;
  if (d.arm) u = std::max(u, d.arm->utime);
  if (d.tracked) u = std::max(u, d.tracked->utime);
  if (d.grip) u = std::max(u, d.grip->utime);
  if (d.belt) u = std::max(u, d.belt->utime);
  if (d.command) u = std::max(u, d.command->utime);
  for (const auto& [node, h] : d.health) u = std::max(u, h.utime);
  return u;
}

PlotSample Scene::plot_sample() const {
  const Impl& d = *d_;
  PlotSample p;
  // Against the simulator's truth at the message's own time, where it has a part there (the nearest).
  const auto truth_error_mm = [&](const Transform& X, std::int64_t utime) -> std::optional<double> {
    const int id = d.nearest_part(X.translation(), utime);
    if (id < 0) return std::nullopt;
    const std::optional<Transform> T = d.truth_at(id, utime);
    if (!T || (T->translation() - X.translation()).norm() >= 0.5) return std::nullopt;
    return (T->translation() - X.translation()).norm() * 1e3;
  };
  if (d.tracked && d.tracked->has_pose) p.tracked_mm = truth_error_mm(d.tracked->X_RW, d.tracked->utime);
  if (d.grip) {
    p.target_mm = d.grip->pos_err_m * 1e3;
    // The predictor while it follows a part (as the demo's report has it).
    if (d.grip->phase == grip_status_t::PHASE_TRACK || d.grip->phase == grip_status_t::PHASE_GRIP)
      p.predicted_mm = truth_error_mm(d.grip->X_RW_pred, d.grip->utime);
  }
  if (d.latency) p.latency_ms = d.latency->ms, p.latency_features_seq = d.latency->features_seq;
  return p;
}

std::string Scene::frame_json(double t_s) const {
  const Impl& d = *d_;
  const PlotSample sample = plot_sample();
  json j = {{"type", "scene"}, {"t", t_s}, {"utime", newest_utime()}};
  std::optional<Transform> X_RF;
  if (d.arm) {
    X_RF = d.X_RF();
    json pts = json::array();
    for (const Vec3& p : arm_points()) pts.push_back(vec3(p));
    j["arm"] = {{"utime", d.arm->utime}, {"q", {d.arm->q[0], d.arm->q[1], d.arm->q[2], d.arm->q[3], d.arm->q[4], d.arm->q[5]}},
                {"points", pts}, {"X_RF", mat16(*X_RF)}, {"X_RG", mat16(*X_RF * d.cell().X_FG)},
                {"opening_m", d.arm->opening}, {"closed", d.arm->closed}, {"holding", d.arm->holding}, {"mode", d.arm->mode}};
    json cams = json::array();
    for (const CameraView& c : d.cell().cameras) cams.push_back(mat16(*X_RF * c.X_FC));
    j["cameras"] = cams;
  }
  if (d.tracked) {
    json t = {{"utime", d.tracked->utime}, {"has_pose", d.tracked->has_pose}, {"status", d.tracked->status},
              {"quality", d.tracked->quality}, {"processing_ms", d.tracked->processing_ms}, {"features", d.tracked->features}};
    if (d.tracked->has_pose) {
      t["X_RW"] = mat16(d.tracked->X_RW);
      // The 3-sigma ellipsoid of the position: principal axes as columns, scaled.
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(d.tracked->cov_p_R);
      json axes = json::array();
      for (int k = 0; k < 3; ++k) axes.push_back(vec3(es.eigenvectors().col(k) * 3.0 * std::sqrt(std::max(0.0, es.eigenvalues()[k]))));
      t["sigma3_axes"] = axes;
      if (sample.tracked_mm) t["truth_error_mm"] = *sample.tracked_mm;
    }
    j["tracked"] = t;
  }
  if (d.grip) {
    json g = {{"utime", d.grip->utime}, {"phase", phase_name(d.grip->phase)}, {"X_RW_pred", mat16(d.grip->X_RW_pred)},
              {"pos_err_mm", d.grip->pos_err_m * 1e3}, {"rot_err_deg", d.grip->rot_err_rad * 180 / M_PI},
              {"horizon_s", d.grip->horizon_s}, {"message", d.grip->message}};
    if (X_RF) g["X_RGb"] = mat16(*X_RF * d.cell().X_FG * d.grip->X_GpGb);
    if (d.cell().X_WGa) g["X_RGa"] = mat16(d.grip->X_RW_pred * *d.cell().X_WGa);
    json path = json::array();
    for (const Vec3& p : d.grip->path) path.push_back(vec3(p));
    g["path"] = path;
    g["path_dt_s"] = d.grip->path_dt_s;
    if (sample.predicted_mm) g["truth_error_mm"] = *sample.predicted_mm;
    j["grip"] = g;
  }
  if (!d.truth.empty()) {
    json parts = json::array();
    for (const auto& [id, X] : d.truth) parts.push_back({{"id", id}, {"X_RW", mat16(X)}});
    j["truth"] = {{"utime", d.truth_utime}, {"parts", parts}};
  }
  if (d.command) {
    json c = {{"utime", d.command->utime}, {"mode", d.command->mode}, {"features_seq", d.command->features_seq}};
    if (d.command->features_utime > 0) c["features_age_ms"] = 1e-3 * static_cast<double>(d.command->utime - d.command->features_utime);
    if (sample.latency_ms) c["latency_ms"] = *sample.latency_ms, c["latency_features_seq"] = sample.latency_features_seq;
    j["command"] = c;
  }
  {
    // The grasps scored: the log's (up to the newest message taken) or this scene's own, the last 100.
    std::vector<const GraspScore*> shown;
    if (d.history) {
      for (const GraspScore& g : *d.history)
        if (g.stamp <= d.newest_stamp) shown.push_back(&g);
    } else {
      for (const GraspScore& g : d.grasps) shown.push_back(&g);
    }
    json gs = json::array();
    for (std::size_t i = shown.size() > kGraspsPerFrame ? shown.size() - kGraspsPerFrame : 0; i < shown.size(); ++i) {
      const GraspScore& g = *shown[i];
      json e = {{"n", i + 1}, {"utime", g.utime}, {"part", g.part}, {"held", g.held}};
      if (g.error_mm >= 0) e["mm"] = g.error_mm, e["deg"] = g.error_deg;
      gs.push_back(e);
    }
    j["grasps"] = gs;
  }
  if (d.belt) j["belt"] = {{"utime", d.belt->utime}, {"travel_m", d.belt->travel_m}, {"direction_R", vec3(d.belt->direction_R)}};
  json h = json::object();
  for (const auto& [node, n] : d.health)
    h[node] = {{"received", n.received}, {"rejected", n.rejected}, {"late", n.late}, {"last_error", n.last_error}, {"reasons", n.reasons}};
  j["health"] = h;
  json r = json::object();
  for (const auto& [why, n] : d.refused) r[why] = n;
  j["viewer"] = {{"taken", d.taken}, {"refused", r}};
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace vgrip::view
