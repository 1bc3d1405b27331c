// --key-file and --insecure, for the commands whose nodes send (planner) or execute (simulator) arm
// commands; `vgrip keygen FILE` makes a key file.
#pragma once

#include <CLI/CLI.hpp>

#include <chrono>
#include <optional>
#include <string>

#include "vgrip/msgs/auth.hpp"

namespace vgrip::apps {

struct CommandKeyArgs {
  std::string key_file;
  bool insecure = false;
  void add_to(CLI::App* c);
  /// The key from --key-file; none with --insecure; neither given: std::invalid_argument saying what to do.
  std::optional<msgs::CommandKey> load(const std::string& who) const;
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
