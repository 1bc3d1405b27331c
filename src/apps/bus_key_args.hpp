// --key-file, --key-overlap and --insecure, for every command whose node reads or writes the cell bus;
// `vgrip keygen FILE` makes a key file.
#pragma once

#include <CLI/CLI.hpp>

#include <chrono>
#include <memory>
#include <string>

#include "vgrip/msgs/auth.hpp"

namespace vgrip::apps {

/// The bus key a node runs with: its BusAuth (insecure with --insecure) and, with --key-file, the watch
/// that takes a key change without a stop (msgs::KeyFileWatch).
struct BusKey {
  msgs::BusAuth auth;
  std::shared_ptr<msgs::KeyFileWatch> watch;
  void poll() const;  ///< call from the node's loop
};

struct BusKeyArgs {
  std::string key_file;
  bool insecure = false;
  double overlap_s = 60;
  void add_to(CLI::App* c);
  /// From --key-file (watched), or insecure with --insecure; neither or both: std::invalid_argument
  /// saying what to do.
  BusKey load(const std::string& who) const;
};

/// While a node runs with --insecure: a warning on stderr at most once a wall-clock second (tick() it often).
class InsecureWarning {
 public:
  InsecureWarning(std::string who, bool on) : who_(std::move(who)), on_(on) {}
  void tick();

 private:
  std::string who_;
  bool on_;
  std::chrono::steady_clock::time_point next_{};
};

void add_keygen_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::apps
