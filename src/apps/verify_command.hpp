// `vgrip verify`: the chapter's verification experiment (section 5) with a report, its Fig. 11 and 12,
// and the goals met or missed.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

void add_verify_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::apps
