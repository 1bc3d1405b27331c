// `--config FILE.yaml` for every vgrip command: a YAML mapping of the chosen command's long options,
// e.g. `speed: 0.3`, `belt_speed: 0.3` (underscores read as dashes), lists for options of several values,
// true/false for flags. An option given on the command line wins over the file; an unknown key is an error.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

/// Adds `--config` to `app` (given anywhere after the subcommand) and reads it as YAML for the
/// subcommand chosen. Call before the subcommands are added: they inherit the fall-through to `app`.
void add_yaml_config(CLI::App& app);

}  // namespace vgrip::apps
