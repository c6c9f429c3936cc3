// A command-line option for a closed set of names mapped to an enum (--mode, --sfm, --surface):
// --help shows the names and the default, a value outside them is refused with the names listed,
// and the enum's numbers are not accepted in their place.
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <string>
#include <vector>

namespace jointdq::app {

template <class E>
CLI::Option* AddEnumOption(CLI::App* cmd, const std::string& name, E& target,
                           const std::map<std::string, E>& names, const std::string& help) {
  std::vector<std::string> keys;
  std::string current;
  for (const auto& [key, value] : names) {
    keys.push_back(key);
    if (value == target) current = key;
  }
  return cmd
      ->add_option_function<std::string>(
          name, [&target, names](const std::string& s) { target = names.at(s); }, help)
      ->check(CLI::IsMember(keys))
      ->default_str(current);
}

}  // namespace jointdq::app
