#include "vgrip/msgs/relay.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace vgrip::msgs {

bool FaultSpec::clean() const {
  return drop == 0 && delay_s == 0 && jitter_s == 0 && spike_prob == 0 && duplicate == 0 && reorder == 0 && outage_from_s < 0;
}

void FaultSpec::validate() const {
  for (const auto& [name, p] : {std::pair{"drop", drop}, std::pair{"spike_prob", spike_prob}, std::pair{"dup", duplicate},
                                std::pair{"reorder", reorder}})
    if (!(p >= 0 && p <= 1)) throw std::invalid_argument(std::string("fault ") + name + " = " + std::to_string(p) + ": a probability in [0, 1]");
  for (const auto& [name, t] : {std::pair{"delay", delay_s}, std::pair{"jitter", jitter_s}, std::pair{"spike", spike_s}})
    if (!(t >= 0 && std::isfinite(t))) throw std::invalid_argument(std::string("fault ") + name + " = " + std::to_string(t) + " s: must be >= 0");
  if (outage_from_s >= 0 && !(outage_to_s > outage_from_s))
    throw std::invalid_argument("fault outage: FROM-TO with TO > FROM >= 0");
}

std::pair<std::string, FaultSpec> parse_fault(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0)
    throw std::invalid_argument("--fault '" + text + "': CHANNEL_REGEX:key=value,... expected");
  const std::string channel = text.substr(0, colon);
  try {
    std::regex check(channel);
  } catch (const std::regex_error&) {
    throw std::invalid_argument("--fault '" + text + "': '" + channel + "' is not a regular expression");
  }
  FaultSpec f;
  std::stringstream items(text.substr(colon + 1));
  std::string item;
  while (std::getline(items, item, ',')) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("--fault '" + text + "': '" + item + "' is not key=value");
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    const auto number = [&](const std::string& v) {
      std::size_t used = 0;
      double x = 0;
      try {
        x = std::stod(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != v.size() || v.empty()) throw std::invalid_argument("--fault '" + text + "': '" + v + "' is not a number");
      return x;
    };
    if (key == "drop") f.drop = number(value);
    else if (key == "delay") f.delay_s = number(value);
    else if (key == "jitter") f.jitter_s = number(value);
    else if (key == "spike") f.spike_s = number(value);
    else if (key == "spike_prob") f.spike_prob = number(value);
    else if (key == "dup") f.duplicate = number(value);
    else if (key == "reorder") f.reorder = number(value);
    else if (key == "outage") {
      const std::size_t dash = value.find('-', 1);
      if (dash == std::string::npos) throw std::invalid_argument("--fault '" + text + "': outage=FROM-TO expected");
      f.outage_from_s = number(value.substr(0, dash));
      f.outage_to_s = number(value.substr(dash + 1));
    } else {
      throw std::invalid_argument("--fault '" + text + "': unknown key '" + key +
                                  "' (drop, delay, jitter, spike, spike_prob, dup, reorder, outage)");
    }
  }
  if (f.spike_s > 0 && f.spike_prob == 0) f.spike_prob = 0.05;
  f.validate();
  return {channel, f};
}

Relay::Relay(lcm::LCM& from, lcm::LCM& to, const std::string& channels, std::vector<std::pair<std::string, FaultSpec>> faults,
             unsigned seed, std::function<double()> now)
    : from_(from.getUnderlyingLCM()), to_(to), faults_(std::move(faults)), rng_(seed), now_(std::move(now)) {
  for (const auto& [pattern, f] : faults_) f.validate();
  sub_ = lcm_subscribe(from_, channels.c_str(), &Relay::on_c_message, this);
  if (!sub_) throw std::runtime_error("relay: cannot subscribe to '" + channels + "'");
}

Relay::~Relay() {
  if (sub_) lcm_unsubscribe(from_, sub_);
}

void Relay::on_c_message(const lcm_recv_buf_t* rbuf, const char* channel, void* self) {
  static_cast<Relay*>(self)->on_message(channel, static_cast<const std::uint8_t*>(rbuf->data), rbuf->data_size);
}

const FaultSpec& Relay::fault_of(const std::string& channel) {
  static const FaultSpec kClean;
  auto it = fault_cache_.find(channel);
  if (it != fault_cache_.end()) return *it->second;
  const FaultSpec* f = &kClean;
  for (const auto& [pattern, spec] : faults_)
    if (std::regex_match(channel, std::regex(pattern))) {
      f = &spec;
      break;
    }
  fault_cache_[channel] = f;
  return *f;
}

void Relay::queue(double due, const std::string& channel, std::vector<std::uint8_t> data) {
  pending_.push_back({due, order_++, channel, std::move(data)});
}

void Relay::on_message(const std::string& channel, const std::uint8_t* data, std::size_t size) {
  RelayCounts& c = counts_[channel];
  ++c.received;
  const FaultSpec& f = fault_of(channel);
  const double now = now_();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  // Every decision is drawn, faulty or not, so that one channel's faults do not shift another's.
  const double r_drop = u(rng_), r_jitter = u(rng_), r_spike = u(rng_), r_dup = u(rng_), r_reorder = u(rng_);
  if (f.outage_from_s >= 0 && now >= f.outage_from_s && now < f.outage_to_s) return void(++c.dropped);
  if (r_drop < f.drop) return void(++c.dropped);
  double delay = f.delay_s + f.jitter_s * r_jitter;
  if (r_spike < f.spike_prob) delay += f.spike_s;
  if (delay > 0) ++c.delayed;
  std::vector<std::uint8_t> bytes(data, data + size);
  const int copies = r_dup < f.duplicate ? 2 : 1;
  if (copies == 2) ++c.duplicated;
  // Reordering: this message waits for the next one of its channel and goes right after it.
  auto held = held_.find(channel);
  if (held == held_.end() && r_reorder < f.reorder) {
    ++c.reordered;
    held_[channel] = Pending{now + delay, 0, channel, std::move(bytes)};
    return;
  }
  for (int k = 0; k < copies; ++k) queue(now + delay, channel, bytes);
  if (held != held_.end()) {
    queue(std::max(now + delay, held->second.due), channel, std::move(held->second.data));
    held_.erase(held);
  }
}

int Relay::poll() {
  const double now = now_();
  // A message held back for reordering goes out anyway once no other came for 0.1 s: reordered, not lost.
  for (auto it = held_.begin(); it != held_.end();) {
    if (it->second.due + 0.1 <= now) {
      queue(now, it->first, std::move(it->second.data));
      it = held_.erase(it);
    } else {
      ++it;
    }
  }
  std::stable_sort(pending_.begin(), pending_.end(),
                   [](const Pending& a, const Pending& b) { return a.due < b.due || (a.due == b.due && a.order < b.order); });
  std::size_t n = 0;
  while (n < pending_.size() && pending_[n].due <= now) ++n;
  // Take the due ones out before publishing: a publish may deliver back into this relay (memq).
  std::vector<Pending> due(std::make_move_iterator(pending_.begin()), std::make_move_iterator(pending_.begin() + static_cast<long>(n)));
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<long>(n));
  for (const Pending& p : due) {
    to_.publish(p.channel, p.data.data(), static_cast<unsigned>(p.data.size()));
    ++counts_[p.channel].forwarded;
  }
  return static_cast<int>(due.size());
}

double Relay::next_due() const {
  double t = std::numeric_limits<double>::infinity();
  for (const Pending& p : pending_) t = std::min(t, p.due);
  return t;
}

std::string Relay::summary() const {
  std::ostringstream o;
  for (const auto& [ch, c] : counts_)
    o << ch << ": received " << c.received << ", forwarded " << c.forwarded << ", dropped " << c.dropped << ", duplicated "
      << c.duplicated << ", reordered " << c.reordered << ", delayed " << c.delayed << "\n";
  return o.str();
}

}  // namespace vgrip::msgs
