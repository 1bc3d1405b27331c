// `vgrip relay`: forwards LCM traffic between two URLs with injected faults (loss, delay, spikes,
// duplication, reordering, outages) per channel, for fault-injection runs of the cell's processes.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

void add_relay_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::apps
