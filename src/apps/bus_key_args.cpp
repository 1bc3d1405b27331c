#include "bus_key_args.hpp"
#include "report_errors.hpp"

#include <cstdio>
#include <memory>

namespace vgrip::apps {

void BusKey::poll() const {
  if (watch)
    watch->poll(std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

void BusKeyArgs::add_to(CLI::App* c) {
  c->add_option("--key-file", key_file,
                "the cell's key (mode 0600; vgrip keygen FILE makes one): every message sent is sealed with it "
                "(HMAC-SHA256), every one taken must be; FILE.next beside it is accepted as well (a key change)");
  c->add_option("--key-overlap", overlap_s, "after a key change (FILE replaced): seconds the old key is still accepted")
      ->check(CLI::Range(0.0, 86400.0));
  c->add_flag("--insecure", insecure, "run without a key: nothing sealed, nothing checked (warned every second)");
}

BusKey BusKeyArgs::load(const std::string& who) const {
  if (!key_file.empty() && insecure) throw std::invalid_argument("give --key-file or --insecure, not both");
  BusKey k;
  if (!key_file.empty()) {
    k.watch = std::make_shared<msgs::KeyFileWatch>(key_file, k.auth, overlap_s);
    return k;
  }
  if (!insecure)
    throw std::invalid_argument(who + " is on the cell bus: give --key-file FILE (the cell's key, mode 0600; "
                                      "vgrip keygen FILE makes one), or --insecure to run without authentication");
  return k;  // the node warns while it runs (InsecureWarning)
}

void InsecureWarning::tick() {
  if (!on_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now < next_) return;
  next_ = now + std::chrono::seconds(1);
  std::fprintf(stderr, "%s: WARNING: running --insecure: nothing on the bus is authenticated, any packet on it can feed this node\n",
               who_.c_str());
}

void add_keygen_command(CLI::App& app, int& exit_code) {
  auto path = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand("keygen", "Write a fresh random cell key (mode 0600; refuses to overwrite)");
  c->add_option("file", *path, "key file to create")->required();
  c->callback([path, &exit_code] {
    exit_code = report_errors("keygen", [&] {
      msgs::CellKey::write_new_file(*path);
      std::printf("key written to %s (mode 0600): give it to every node of the cell with --key-file\n", path->c_str());
      return 0;
    });
  });
}

}  // namespace vgrip::apps
