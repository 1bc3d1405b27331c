#include "yaml_config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <memory>
#include <sstream>

namespace vgrip::apps {

namespace {

/// CLI11's config reader for YAML, with the parents set to the subcommand chain that was parsed.
class YamlConfig : public CLI::Config {
 public:
  explicit YamlConfig(const CLI::App& root) : root_(root) {}

  std::string to_config(const CLI::App* app, bool default_also, bool, std::string) const override {
    std::ostringstream out;
    for (const CLI::Option* o : app->get_options()) {
      if (!o->get_configurable() || o->get_lnames().empty()) continue;
      std::vector<std::string> v = o->results();
      if (v.empty() && default_also && !o->get_default_str().empty()) v = {o->get_default_str()};
      if (v.empty()) continue;
      out << o->get_lnames().front() << ": ";
      if (v.size() == 1) {
        out << YAML::Node(v.front()) << "\n";
      } else {
        out << "[";
        for (std::size_t i = 0; i < v.size(); ++i) out << (i ? ", " : "") << YAML::Node(v[i]);
        out << "]\n";
      }
    }
    return out.str();
  }

  std::vector<CLI::ConfigItem> from_config(std::istream& in) const override {
    YAML::Node doc;
    try {
      doc = YAML::Load(in);
    } catch (const YAML::Exception& e) {
      throw CLI::ConversionError(std::string("--config: not YAML: ") + e.what());
    }
    std::vector<std::string> parents;
    const CLI::App* a = &root_;
    for (;;) {
      const std::vector<const CLI::App*> subs = a->get_subcommands([](const CLI::App* s) { return s->parsed() > 0; });
      if (subs.empty()) break;
      a = subs.front();
      parents.push_back(a->get_name());
    }
    std::vector<CLI::ConfigItem> items;
    if (doc.IsNull()) return items;
    if (!doc.IsMap()) throw CLI::ConversionError("--config: a YAML mapping of option names to values expected");
    for (const auto& kv : doc) {
      CLI::ConfigItem item;
      item.parents = parents;
      // A key that is itself a list or a mapping (`{}: 1`, found by the fuzzer) has no string to give.
      if (!kv.first.IsScalar()) throw CLI::ConversionError("--config: option names must be plain words, not lists or mappings");
      item.name = kv.first.as<std::string>();
      std::replace(item.name.begin(), item.name.end(), '_', '-');
      if (a->get_option_no_throw("--" + item.name) == nullptr)
        throw CLI::ConversionError("--config: '" + kv.first.as<std::string>() + "' is not an option of vgrip " +
                                   CLI::detail::join(parents, " "));
      const YAML::Node& v = kv.second;
      if (v.IsScalar()) {
        item.inputs.push_back(v.as<std::string>());
      } else if (v.IsSequence()) {
        for (const auto& e : v) {
          if (!e.IsScalar()) throw CLI::ConversionError("--config: " + item.name + ": a list of plain values expected");
          item.inputs.push_back(e.as<std::string>());
        }
      } else {
        throw CLI::ConversionError("--config: " + item.name + ": a value or a list of values expected, not a mapping");
      }
      items.push_back(std::move(item));
    }
    return items;
  }

 private:
  const CLI::App& root_;
};

}  // namespace

void add_yaml_config(CLI::App& app) {
  app.fallthrough();
  app.config_formatter(std::make_shared<YamlConfig>(app));
  app.set_config("--config", "", "YAML file of the command's options (name: value; the command line wins)");
  app.allow_config_extras(CLI::config_extras_mode::error);
}

}  // namespace vgrip::apps
