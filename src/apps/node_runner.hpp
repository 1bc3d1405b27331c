// How a node process runs (`vgrip tracker`, `vgrip planner run`): live on an LCM URL until stopped,
// optionally answering the simulator's lockstep; or fed from a recorded log (a file:// URL), every
// recorded message in order over memq:// and as fast as the node goes, its outputs written to a log.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

#include "bus_key_args.hpp"
#include "vgrip/msgs/channels.hpp"
#include "vgrip/runtime/health.hpp"

namespace vgrip::apps {

struct NodeRun {
  std::string name;                  ///< for messages, and as it answers in lockstep
  std::string lcm_url;               ///< a file:// URL (not mode=w): replay that log
  std::string replay_out;            ///< replay: the node's outputs go to this LCM log
  double duration = 0;               ///< live: wall seconds, 0 = until SIGINT/SIGTERM
  bool lockstep = false;             ///< live: answer the channel below in step_ack_t
  BusKey key;                        ///< the cell's key (watched for a change while live), or insecure (warned every second)
  std::string stepping_channel;      ///< the input that paces the node (stereo for the tracker, arm status for the planner)
  std::vector<std::string> outputs;  ///< the channels the node publishes: not fed back to it on replay
  msgs::Channels channels;
  std::function<void()> tick;        ///< live: called between messages (at least every 50 ms), if set
};

/// The options every node command takes, and the NodeRun they make.
struct NodeArgs {
  std::string lcm_url, prefix, replay_out;
  double duration = 0;
  bool lockstep = false;
  BusKeyArgs key;
  /// --lcm-url, --channel-prefix, --duration, --lockstep (answering `stepping_what`), --replay-out, and
  /// the key's options (a replay verifies the log with the key, or takes it as recorded with --insecure).
  void add_to(CLI::App* c, const std::string& stepping_what);
  bool replaying() const { return lcm_url.rfind("file://", 0) == 0; }  ///< fed from a log (see run_node)
  NodeRun run(const std::string& name, const msgs::Channels& channels, const std::string& stepping_channel,
              std::vector<std::string> outputs) const;
};

/// " STALLED: ..." naming the inputs with nothing accepted for a second or more (Health::stalled), or "".
std::string stalled_inputs(const runtime::Health& h);

/// `make` builds the node on the LCM it is given and returns a one-line status for the progress log; the
/// status function owns the node (it ends before the LCM it runs on).
int run_node(const NodeRun& r, const std::function<std::function<std::string()>(lcm::LCM&)>& make);

}  // namespace vgrip::apps
