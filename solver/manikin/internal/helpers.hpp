// Private to solver/manikin: helpers its source files share (not installed, not included from
// outside the module).
#pragma once

#include <string>
#include <string_view>

namespace marionette::manikin::internal {

/// 'text': a name or key as the module's messages quote it.
inline std::string in_quotes(std::string_view s) {
  std::string r;
  r.reserve(s.size() + 2);
  r.push_back('\'');
  r.append(s);
  r.push_back('\'');
  return r;
}

}  // namespace marionette::manikin::internal
