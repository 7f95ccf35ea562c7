#include "io/json_locator.hpp"

#include <cstdint>
#include <unordered_set>
#include <utility>
#include <vector>

namespace turboadmm::detail {
namespace {

struct Frame {
  std::size_t path_length = 0;  // the container's own path is path_.substr(0, path_length)
  bool is_array = false;
  int next_index = 0;
  std::unordered_set<std::string> keys;  // objects only, to spot duplicates
};

void append_utf8(std::uint32_t cp, std::string& out) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

// A single forward pass. The text is known to be valid JSON, so the scanner only has
// to tell tokens apart, not to diagnose them. Iterative (explicit stack) so that deep
// nesting cannot overflow the call stack. The path of the current value is one string,
// extended and cut back as the scan enters and leaves members: no allocation per value.
class Scanner {
 public:
  static constexpr std::size_t kMaxDepth = 64;

  // With a `target`, stops at the value of that path; without, scans for duplicate keys.
  Scanner(const std::string& text, const std::string* target) : text_(text), target_(target) {}

  // Line of the target's value (0 if absent), or 0 after a full duplicate scan.
  int run() {
    if (text_.compare(0, 3, "\xEF\xBB\xBF") == 0) pos_ = 3;  // nlohmann skips a BOM too
    std::vector<Frame> stack;
    for (;;) {
      skip_whitespace();
      if (target_ && path_ == *target_) return line_;
      const char c = peek();
      if ((c == '{' || c == '[') && stack.size() >= kMaxDepth) {
        skip_container();
      } else if (c == '{' || c == '[') {
        ++pos_;
        stack.push_back(Frame{path_.size(), c == '[', 0, {}});
        skip_whitespace();
        if (peek() != '}' && peek() != ']') {
          enter_next_member(stack.back());
          continue;
        }
        ++pos_;  // empty container
        stack.pop_back();
      } else if (c == '"') {
        read_string();
      } else {
        skip_scalar();
      }
      if (!close_until_next(stack)) return 0;
      if (!target_ && !duplicate_.empty()) return 0;
    }
  }

  const std::string& duplicate() const { return duplicate_; }
  int duplicate_line() const { return duplicate_line_; }

 private:
  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }

  void skip_whitespace() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
      } else if (c != ' ' && c != '\t' && c != '\r') {
        return;
      }
      ++pos_;
    }
  }

  // Beyond kMaxDepth nothing is recorded: paths grow with depth, so recording them all
  // would cost memory quadratic in the nesting (no scenario nests deeper than 5).
  void skip_container() {
    std::size_t depth = 0;
    do {
      const char c = text_[pos_];
      if (c == '"') {
        read_string();
        continue;
      }
      if (c == '{' || c == '[') ++depth;
      if (c == '}' || c == ']') --depth;
      if (c == '\n') ++line_;
      ++pos_;
    } while (depth > 0 && pos_ < text_.size());
  }

  void skip_scalar() {  // numbers, true, false, null
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == ',' || c == ']' || c == '}' || c == ' ' || c == '\t' || c == '\r' ||
          c == '\n')
        return;
      ++pos_;
    }
  }

  std::uint32_t read_hex4() {
    std::uint32_t v = 0;
    for (int k = 0; k < 4 && pos_ < text_.size(); ++k) {
      const char c = text_[pos_++];
      v <<= 4;
      if (c >= '0' && c <= '9') v |= static_cast<std::uint32_t>(c - '0');
      else if (c >= 'a' && c <= 'f') v |= static_cast<std::uint32_t>(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') v |= static_cast<std::uint32_t>(c - 'A' + 10);
    }
    return v;
  }

  // Decoded like nlohmann decodes it, so that object keys compare equal to its keys.
  std::string read_string() {
    std::string out;
    ++pos_;  // opening quote
    while (pos_ < text_.size() && text_[pos_] != '"') {
      const char c = text_[pos_++];
      if (c != '\\') {
        out += c;
        continue;
      }
      const char e = pos_ < text_.size() ? text_[pos_++] : '\0';
      switch (e) {
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': append_utf8(read_code_point(), out); break;
        default: out += e;  // '"', '\\', '/'
      }
    }
    ++pos_;  // closing quote
    return out;
  }

  std::uint32_t read_code_point() {
    std::uint32_t cp = read_hex4();
    const bool high_surrogate = cp >= 0xD800 && cp < 0xDC00;
    if (high_surrogate && text_.compare(pos_, 2, "\\u") == 0) {
      pos_ += 2;
      const std::uint32_t low = read_hex4();
      cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
    }
    return cp;
  }

  // Sets path_ to the path of the container's next member (after reading its key).
  void enter_next_member(Frame& frame) {
    path_.resize(frame.path_length);
    if (frame.is_array) {
      path_ += '[';
      path_ += std::to_string(frame.next_index++);
      path_ += ']';
      return;
    }
    skip_whitespace();
    std::string key = read_string();
    skip_whitespace();
    ++pos_;  // ':'
    if (frame.path_length > 0) path_ += '.';
    path_ += key;
    if (!target_ && !frame.keys.insert(std::move(key)).second && duplicate_.empty()) {
      duplicate_ = path_;
      duplicate_line_ = line_;
    }
  }

  // After a value: pops every container that closes here. Returns false when the root
  // value is complete, true with `path` set when another member or element follows.
  bool close_until_next(std::vector<Frame>& stack) {
    while (!stack.empty()) {
      skip_whitespace();
      const char c = peek();
      ++pos_;
      if (c == ',') {
        enter_next_member(stack.back());
        return true;
      }
      stack.pop_back();  // '}' or ']'
    }
    return false;
  }

  const std::string& text_;
  const std::string* target_;
  std::string path_;       // of the value that starts next
  std::string duplicate_;  // path of the first repeated key
  int duplicate_line_ = 0;
  std::size_t pos_ = 0;
  int line_ = 1;
};

}  // namespace

JsonLocator::JsonLocator(const std::string& text) : text_(text) {
  Scanner scanner(text_, nullptr);
  scanner.run();
  duplicate_path_ = scanner.duplicate();
  duplicate_line_ = scanner.duplicate_line();
}

int JsonLocator::line_of(const std::string& path) const { return Scanner(text_, &path).run(); }

}  // namespace turboadmm::detail
