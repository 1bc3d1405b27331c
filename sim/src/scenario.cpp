#include "vgrip/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

namespace vgrip::sim {

double BeltProfile::speed_at(double t, double before) const {
  if (points.empty() || t < points.front().t_s) return before;
  for (std::size_t i = 1; i < points.size(); ++i)
    if (t < points[i].t_s) {
      const Point &a = points[i - 1], &b = points[i];
      return a.speed_mps + (b.speed_mps - a.speed_mps) * (t - a.t_s) / (b.t_s - a.t_s);
    }
  return points.back().speed_mps;
}

BeltProfile BeltProfile::parse(const std::vector<std::string>& items) {
  BeltProfile p;
  for (const std::string& s : items) {
    const auto bad = [&](const std::string& why) { return std::invalid_argument("belt profile point '" + s + "': " + why); };
    const std::size_t colon = s.find(':');
    if (colon == std::string::npos) throw bad("not T:V (seconds:metres per second)");
    Point pt;
    std::size_t n1 = 0, n2 = 0;
    try {
      pt.t_s = std::stod(s.substr(0, colon), &n1);
      pt.speed_mps = std::stod(s.substr(colon + 1), &n2);
    } catch (const std::logic_error&) {  // std::stod's invalid_argument or out_of_range
      throw bad("not T:V (seconds:metres per second)");
    }
    if (n1 != colon || n2 != s.size() - colon - 1) throw bad("not T:V (seconds:metres per second)");
    if (!std::isfinite(pt.t_s) || !std::isfinite(pt.speed_mps)) throw bad("not finite");
    if (pt.t_s < 0) throw bad("negative time");
    if (std::abs(pt.speed_mps) > 2.0) throw bad("faster than 2 m/s");
    if (!p.points.empty() && !(pt.t_s > p.points.back().t_s)) throw bad("times must increase");
    p.points.push_back(pt);
  }
  return p;
}

BeltProfile BeltProfile::random_events(int n, double nominal, double duration_s, unsigned seed) {
  constexpr double kRamp = 0.2, kApart = 0.5;
  if (n < 0) throw std::invalid_argument("belt events: a count >= 0");
  if (n > 0 && !(duration_s - 2.0 > n * (kApart + 3.0 + kRamp))) throw std::invalid_argument("belt events: the run is too short for " + std::to_string(n));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> when(1.0, duration_s - 1.0), factor(0.7, 1.3), stop_s(0.5, 3.0), kind(0.0, 1.0);
  std::vector<double> times(static_cast<std::size_t>(n));
  for (double& t : times) t = when(rng);
  std::sort(times.begin(), times.end());
  BeltProfile p;
  double speed = nominal, free_from = 0;  // the belt's speed after the last point; when the next change may start
  const auto ramp_to = [&](double t, double v) {
    p.points.push_back({t, speed});
    p.points.push_back({t + kRamp, v});
    speed = v;
    free_from = t + kRamp + kApart;
  };
  for (double t : times) {
    t = std::max(t, free_from);
    if (kind(rng) < 1.0 / 3) {
      ramp_to(t, 0.0);
      ramp_to(t + kRamp + stop_s(rng), nominal);
    } else {
      ramp_to(t, nominal * factor(rng));
    }
  }
  return p;
}

std::string BeltProfile::to_string() const {
  std::string s;
  char b[48];
  for (const Point& q : points) {
    std::snprintf(b, sizeof b, "%s%.3f:%.4f", s.empty() ? "" : " ", q.t_s, q.speed_mps);
    s += b;
  }
  return s;
}

TruthLog::TruthLog(const std::string& path) : out_(path), path_(path) {
  if (!out_) throw std::runtime_error("cannot write " + path);
  out_ << "t_s,body,x_m,y_m,z_m,qw,qx,qy,qz,held,touches,depth_m\n";
  out_.precision(9);
}

void TruthLog::write(const World& w, const std::vector<GripperContact>& contacts) {
  const auto row = [&](const std::string& body, const Transform& X, bool held, const std::string& touches, double depth) {
    const Eigen::Quaterniond q(X.linear());
    out_ << w.time() << ',' << body << ',' << X.translation().x() << ',' << X.translation().y() << ',' << X.translation().z()
         << ',' << q.w() << ',' << q.x() << ',' << q.y() << ',' << q.z() << ',' << held << ',' << touches << ',' << depth << '\n';
  };
  std::string touches;
  double depth = 0;
  for (const GripperContact& c : contacts) {
    touches += (touches.empty() ? "" : ";") + c.with;
    depth = std::max(depth, c.depth_m);
  }
  row("flange", w.X_RF(), false, touches, depth);
  for (int i = 0; i < w.part_count(); ++i)
    if (!w.part_retired(i)) row("part" + std::to_string(i), w.part_pose(i), w.held_part() == i, "", 0);
  if (!out_) throw std::runtime_error("cannot write " + path_);
}

}  // namespace vgrip::sim
