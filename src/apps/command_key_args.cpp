#include "command_key_args.hpp"
#include "report_errors.hpp"

#include <cstdio>
#include <memory>

namespace vgrip::apps {

void CommandKeyArgs::add_to(CLI::App* c) {
  c->add_option("--key-file", key_file, "secret shared by planner and arm that signs arm commands (HMAC-SHA256); mode 0600; vgrip keygen FILE makes one");
  c->add_flag("--insecure", insecure, "run without a key: arm commands unsigned and unchecked (warned every second)");
}

std::optional<msgs::CommandKey> CommandKeyArgs::load(const std::string& who) const {
  if (!key_file.empty() && insecure) throw std::invalid_argument("give --key-file or --insecure, not both");
  if (!key_file.empty()) return msgs::CommandKey::from_file(key_file);
  if (!insecure)
    throw std::invalid_argument(who + " sends or executes arm commands: give --key-file FILE (the cell's key, mode 0600; "
                                      "vgrip keygen FILE makes one), or --insecure to run without authentication");
  return std::nullopt;  // the node warns while it runs (InsecureWarning)
}

void InsecureWarning::tick() {
  if (!on_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now < next_) return;
  next_ = now + std::chrono::seconds(1);
  std::fprintf(stderr, "%s: WARNING: running --insecure: arm commands are neither signed nor checked, any packet on the bus can move the arm\n",
               who_.c_str());
}

void add_keygen_command(CLI::App& app, int& exit_code) {
  auto path = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand("keygen", "Write a fresh random key for signing arm commands (mode 0600; refuses to overwrite)");
  c->add_option("file", *path, "key file to create")->required();
  c->callback([path, &exit_code] {
    exit_code = report_errors("keygen", [&] {
      msgs::CommandKey::write_new_file(*path);
      std::printf("key written to %s (mode 0600): give it to the planner and the arm side with --key-file\n", path->c_str());
      return 0;
    });
  });
}

}  // namespace vgrip::apps
