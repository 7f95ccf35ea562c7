#pragma once
// Small string helpers of the library's messages. Internal header.

#include <string>
#include <vector>

namespace turboadmm::detail {

// "a, b, c": for the lists of valid names in error messages.
inline std::string join(const std::vector<std::string>& items, const std::string& separator = ", ") {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : separator) + item;
  return out;
}

}  // namespace turboadmm::detail
