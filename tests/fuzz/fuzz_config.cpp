// libFuzzer target: the --config YAML reader every vgrip command takes (a scenario file for vgrip sim),
// through CLI11's parse into options of the kinds the scenario has: numbers with ranges, integers, a
// list, flags, strings. Bad input must end in a CLI11 error, never a crash, a hang or undefined behaviour.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_text_file.hpp"
#include "yaml_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 65536) return 0;
  const std::string path = vgrip::fuzz::scratch_file(data, size, ".yaml");
  CLI::App app{"fuzz"};
  vgrip::apps::add_yaml_config(app);
  CLI::App* sim = app.add_subcommand("sim");
  double belt_speed = 0.2, duration = 10;
  int parts = 3;
  unsigned seed = 1;
  bool fast = false, insecure = false;
  std::string url;
  std::vector<double> place;
  sim->add_option("--belt-speed", belt_speed)->check(CLI::Range(-2.0, 2.0));
  sim->add_option("--parts", parts)->check(CLI::Range(0, 20));
  sim->add_option("--seed", seed);
  sim->add_option("--duration", duration)->check(CLI::PositiveNumber);
  sim->add_option("--lcm-url", url);
  sim->add_option("--place-rad", place)->expected(1, 6)->delimiter(' ');
  sim->add_flag("--fast", fast);
  sim->add_flag("--insecure", insecure);
  try {
    app.parse(std::vector<std::string>{path, "--config", "sim"});
  } catch (const CLI::Error&) {
  }
  return 0;
}
