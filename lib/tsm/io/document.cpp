// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/io/document.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <limits>
#include <cmath>
#include <map>
#include <filesystem>
#include <regex>

#include <yaml-cpp/yaml.h>

#include "tsm/base/errors.hpp"
#include "tsm/io/text.hpp"

namespace tsm {

namespace {

std::string pointer_token(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

std::string describe_type(const Json& v) {
  if (v.is_null()) return "null";
  if (v.is_boolean()) return "a boolean";
  if (v.is_number()) return "a number";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "a list";
  return "a mapping";
}

// ---------------------------------------------------------------------------------
// JSON: a small recursive-descent parser (RFC 8259) that records the line of every
// value; nlohmann's parser does not expose positions.
class JsonParser {
 public:
  // `list_scalar_lines`: record the lines of scalars inside lists too (Document::lines).
  JsonParser(const std::string& text, Document& doc, bool list_scalar_lines)
      : s_(text), doc_(doc), list_scalar_lines_(list_scalar_lines) {}

  Json parse() {
    skip_space();
    if (i_ >= s_.size()) fail("empty document, expected a JSON value");
    Json v = value("");
    skip_space();
    if (i_ < s_.size()) fail("unexpected text after the JSON value");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& message) {
    throw InputError(doc_.file, line_, "JSON syntax error: " + message);
  }

  void skip_space() {
    while (i_ < s_.size()) {
      const char c = s_[i_];
      if (c == '\n') ++line_;
      else if (c != ' ' && c != '\t' && c != '\r') break;
      ++i_;
    }
  }

  bool consume(char c) {
    skip_space();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }

  void expect(char c, const char* what) {
    if (!consume(c)) fail(std::string("expected ") + what);
  }

  Json value(const std::string& pointer) {
    skip_space();
    if (i_ >= s_.size()) fail("unexpected end of file");
    if (depth_ > 512) fail("nesting deeper than 512 levels");
    doc_.lines.emplace(pointer, line_);
    return unrecorded_value(pointer);
  }

  // A value whose line is not recorded; `pointer` names it for its children.
  Json unrecorded_value(const std::string& pointer) {
    skip_space();
    if (i_ >= s_.size()) fail("unexpected end of file");
    const char c = s_[i_];
    if (c == '{') return object(pointer);
    if (c == '[') return array(pointer);
    if (c == '"') return Json(string());
    if (c == '-' || (c >= '0' && c <= '9')) return number();
    if (s_.compare(i_, 4, "true") == 0) { i_ += 4; return Json(true); }
    if (s_.compare(i_, 5, "false") == 0) { i_ += 5; return Json(false); }
    if (s_.compare(i_, 4, "null") == 0) { i_ += 4; return Json(nullptr); }
    fail(std::string("unexpected character '") + c + "', expected a value");
  }

  Json object(const std::string& pointer) {
    ++i_;
    ++depth_;
    Json out = Json::object();
    if (!consume('}')) {
      do {
        skip_space();
        if (i_ >= s_.size() || s_[i_] != '"') fail("expected a quoted key");
        const int key_line = line_;
        std::string key = string();
        if (out.contains(key)) {
          line_ = key_line;
          fail("duplicate key \"" + excerpt(key) + "\"");
        }
        expect(':', "':' after a key");
        out[key] = value(pointer + "/" + pointer_token(key));
      } while (consume(','));
      expect('}', "',' or '}' in an object");
    }
    --depth_;
    return out;
  }

  Json array(const std::string& pointer) {
    ++i_;
    ++depth_;
    Json out = Json::array();
    if (!consume(']')) {
      do {
        skip_space();
        const bool container = i_ < s_.size() && (s_[i_] == '{' || s_[i_] == '[');
        if (container || list_scalar_lines_)
          out.push_back(value(pointer + "/" + std::to_string(out.size())));
        else
          out.push_back(unrecorded_value(pointer));  // a scalar: no pointer needed
      } while (consume(','));
      expect(']', "',' or ']' in a list");
    }
    --depth_;
    return out;
  }

  unsigned hex4() {
    if (i_ + 4 > s_.size()) fail("truncated \\u escape");
    unsigned v = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = s_[i_++];
      v <<= 4;
      if (c >= '0' && c <= '9') v |= static_cast<unsigned>(c - '0');
      else if (c >= 'a' && c <= 'f') v |= static_cast<unsigned>(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') v |= static_cast<unsigned>(c - 'A' + 10);
      else fail("bad hex digit in \\u escape");
    }
    return v;
  }

  static void append_utf8(std::string& out, unsigned cp) {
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

  std::string string() {
    ++i_;  // opening quote
    std::string out;
    while (true) {
      if (i_ >= s_.size()) fail("unterminated string");
      const char c = s_[i_++];
      if (c == '"') return out;
      if (static_cast<unsigned char>(c) < 0x20) fail("control character inside a string");
      if (c != '\\') {
        out += c;
        continue;
      }
      if (i_ >= s_.size()) fail("unterminated string");
      const char e = s_[i_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          unsigned cp = hex4();
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            if (i_ + 2 > s_.size() || s_[i_] != '\\' || s_[i_ + 1] != 'u')
              fail("unpaired surrogate in \\u escape");
            i_ += 2;
            const unsigned low = hex4();
            if (low < 0xDC00 || low > 0xDFFF) fail("unpaired surrogate in \\u escape");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
            fail("unpaired surrogate in \\u escape");
          }
          append_utf8(out, cp);
          break;
        }
        default: fail(std::string("unknown escape \\") + e);
      }
    }
  }

  Json number() {
    const std::size_t begin = i_;
    bool integral = true;
    if (s_[i_] == '-') ++i_;
    if (i_ >= s_.size() || !std::isdigit(static_cast<unsigned char>(s_[i_])))
      fail("expected a digit");
    if (s_[i_] == '0') ++i_;
    else while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
    if (i_ < s_.size() && s_[i_] == '.') {
      integral = false;
      ++i_;
      if (i_ >= s_.size() || !std::isdigit(static_cast<unsigned char>(s_[i_])))
        fail("expected a digit after the decimal point");
      while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
    }
    if (i_ < s_.size() && (s_[i_] == 'e' || s_[i_] == 'E')) {
      integral = false;
      ++i_;
      if (i_ < s_.size() && (s_[i_] == '+' || s_[i_] == '-')) ++i_;
      if (i_ >= s_.size() || !std::isdigit(static_cast<unsigned char>(s_[i_])))
        fail("expected a digit in the exponent");
      while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
    }
    const char* first = s_.data() + begin;
    const char* last = s_.data() + i_;
    if (integral) {
      std::int64_t v = 0;
      const auto r = std::from_chars(first, last, v);
      if (r.ec == std::errc() && r.ptr == last) return Json(v);
    }
    double d = 0;
    const auto r = std::from_chars(first, last, d);
    if (r.ec != std::errc() || r.ptr != last || !std::isfinite(d))
      fail("number out of range: " + std::string(first, last));
    return Json(d);
  }

  const std::string& s_;
  Document& doc_;
  bool list_scalar_lines_ = true;
  std::size_t i_ = 0;
  int line_ = 1;
  int depth_ = 0;
};

// ---------------------------------------------------------------------------------
// YAML: yaml-cpp parses; plain scalars are resolved by the YAML 1.2 core schema.
Json yaml_scalar(const YAML::Node& node) {
  const std::string& text = node.Scalar();
  if (node.Tag() == "!") return Json(text);  // quoted: always a string
  static const std::regex null_re("~|null|Null|NULL|");
  static const std::regex true_re("true|True|TRUE");
  static const std::regex false_re("false|False|FALSE");
  static const std::regex int_re("[-+]?[0-9]+");
  static const std::regex float_re(
      "[-+]?(\\.[0-9]+|[0-9]+(\\.[0-9]*)?)([eE][-+]?[0-9]+)?");
  static const std::regex inf_re("[-+]?\\.(inf|Inf|INF)");
  static const std::regex nan_re("\\.(nan|NaN|NAN)");
  if (std::regex_match(text, null_re)) return Json(nullptr);
  if (std::regex_match(text, true_re)) return Json(true);
  if (std::regex_match(text, false_re)) return Json(false);
  const char* first = text.data() + (text[0] == '+' ? 1 : 0);
  const char* last = text.data() + text.size();
  if (std::regex_match(text, int_re)) {
    std::int64_t v = 0;
    const auto r = std::from_chars(first, last, v);
    if (r.ec == std::errc() && r.ptr == last) return Json(v);
  }
  if (std::regex_match(text, float_re) || std::regex_match(text, int_re)) {
    double d = 0;
    const auto r = std::from_chars(first, last, d);
    if (r.ec == std::errc() && r.ptr == last) return Json(d);
  }
  if (std::regex_match(text, inf_re))
    return Json(text[0] == '-' ? -HUGE_VAL : HUGE_VAL);
  if (std::regex_match(text, nan_re)) return Json(std::nan(""));
  return Json(text);
}

// No real tsm file comes near this; YAML aliases can make a few hundred bytes expand
// to billions of values (an alias bomb), so the expansion is counted before converting.
constexpr std::size_t kMaxYamlValues = 1000000;

// The number of values `node` expands to, saturating past the limit. An alias is the
// node it names, at the same source position, so each position is counted once and
// reused: the count costs the size of the text, not of the expansion.
std::size_t expanded_size(const YAML::Node& node, std::map<int, std::size_t>& sizes, int depth, int& line) {
  if (depth > 512) return 1;  // from_yaml reports the nesting with its line
  const int pos = node.Mark().pos;
  const bool container = node.IsSequence() || node.IsMap();
  if (container && pos >= 0) {
    const auto it = sizes.find(pos);
    if (it != sizes.end()) return it->second;
  }
  std::size_t total = 1;
  if (node.IsSequence()) {
    for (const auto& child : node) total = std::min(kMaxYamlValues + 1, total + expanded_size(child, sizes, depth + 1, line));
  } else if (node.IsMap()) {
    for (const auto& kv : node)
      total = std::min(kMaxYamlValues + 1, total + 1 + expanded_size(kv.second, sizes, depth + 1, line));
  }
  if (container && pos >= 0) sizes.emplace(pos, total);
  if (total > kMaxYamlValues && line == 0) line = node.Mark().line + 1;  // the first to cross: the deepest
  return total;
}

Json from_yaml(const YAML::Node& node, const std::string& pointer, Document& doc, int depth) {
  if (depth > 512) throw InputError(doc.file, node.Mark().line + 1, "nesting deeper than 512 levels");
  if (node.Mark().line >= 0) doc.lines.emplace(pointer, node.Mark().line + 1);
  switch (node.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      return Json(nullptr);
    case YAML::NodeType::Scalar:
      return yaml_scalar(node);
    case YAML::NodeType::Sequence: {
      Json out = Json::array();
      for (std::size_t k = 0; k < node.size(); ++k)
        out.push_back(from_yaml(node[k], pointer + "/" + std::to_string(k), doc, depth + 1));
      return out;
    }
    case YAML::NodeType::Map: {
      Json out = Json::object();
      for (const auto& kv : node) {
        if (!kv.first.IsScalar())
          throw InputError(doc.file, kv.first.Mark().line + 1, "a mapping key must be a plain value");
        const std::string key = kv.first.Scalar();
        if (out.contains(key))
          throw InputError(doc.file, kv.first.Mark().line + 1, "duplicate key \"" + excerpt(key) + "\"");
        out[key] = from_yaml(kv.second, pointer + "/" + pointer_token(key), doc, depth + 1);
      }
      return out;
    }
  }
  return Json(nullptr);
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// ---------------------------------------------------------------------------------
void append_json_string(std::string& out, const std::string& s) {
  out += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      case '\b': out += "\\b"; break;
      case '\f': out += "\\f"; break;
      default:
        if (c < 0x20) {
          static const char* hex = "0123456789abcdef";
          out += "\\u00";
          out += hex[c >> 4];
          out += hex[c & 15];
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  out += '"';
}

bool is_scalar(const Json& v) { return !v.is_array() && !v.is_object(); }

void append_json(std::string& out, const Json& v, int indent) {
  const std::string pad(static_cast<std::size_t>(indent) * 2, ' ');
  const std::string inner(static_cast<std::size_t>(indent + 1) * 2, ' ');
  switch (v.type()) {
    case Json::value_t::null: out += "null"; return;
    case Json::value_t::boolean: out += v.get<bool>() ? "true" : "false"; return;
    case Json::value_t::number_integer: out += std::to_string(v.get<std::int64_t>()); return;
    case Json::value_t::number_unsigned: out += std::to_string(v.get<std::uint64_t>()); return;
    case Json::value_t::number_float: append_number(out, v.get<double>()); return;
    case Json::value_t::string: append_json_string(out, v.get_ref<const std::string&>()); return;
    case Json::value_t::array: {
      if (v.empty()) { out += "[]"; return; }
      bool flat = true;
      for (const auto& e : v) flat = flat && is_scalar(e);
      if (flat) {
        out += '[';
        bool first = true;
        for (const auto& e : v) {
          if (!first) out += ", ";
          first = false;
          append_json(out, e, indent + 1);
        }
        out += ']';
        return;
      }
      out += "[\n";
      bool first = true;
      for (const auto& e : v) {
        if (!first) out += ",\n";
        first = false;
        out += inner;
        append_json(out, e, indent + 1);
      }
      out += '\n' + pad + ']';
      return;
    }
    case Json::value_t::object: {
      if (v.empty()) { out += "{}"; return; }
      out += "{\n";
      bool first = true;
      for (const auto& [key, e] : v.items()) {
        if (!first) out += ",\n";
        first = false;
        out += inner;
        append_json_string(out, key);
        out += ": ";
        append_json(out, e, indent + 1);
      }
      out += '\n' + pad + '}';
      return;
    }
    default:
      throw RunError("cannot serialize a binary or discarded JSON value");
  }
}

}  // namespace

int Document::line_of(const std::string& pointer) const {
  if (source && !lines.count(pointer)) {
    // A scalar inside a list, perhaps: read the text again, recording every line.
    Document full;
    full.file = file;
    JsonParser parser(*source, full, true);
    parser.parse();
    lines = std::move(full.lines);
    source.reset();
  }
  std::string p = pointer;
  while (true) {
    const auto it = lines.find(p);
    if (it != lines.end()) return it->second;
    if (p.empty()) return 0;
    p.erase(p.rfind('/'));
  }
}

Document parse_json_document(const std::string& text, const std::string& file) {
  Document doc;
  doc.file = file;
  JsonParser parser(text, doc, false);
  doc.root = parser.parse();
  doc.source = std::make_shared<const std::string>(text);
  return doc;
}

Document parse_yaml_document(const std::string& text, const std::string& file) {
  Document doc;
  doc.file = file;
  YAML::Node node;
  try {
    node = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(file, e.mark.line >= 0 ? e.mark.line + 1 : 0, "YAML syntax error: " + e.msg);
  }
  std::map<int, std::size_t> sizes;
  int line = 0;
  if (expanded_size(node, sizes, 0, line) > kMaxYamlValues)
    throw InputError(file, line,
                     "the document expands to more than " + std::to_string(kMaxYamlValues) +
                         " values (nested YAML aliases?); expected a data file of ordinary size");
  doc.root = from_yaml(node, "", doc, 0);
  return doc;
}

Document load_document(const std::string& path) {
  const std::string text = read_text_file(path);
  bool json = ends_with(path, ".json");
  if (!json && !ends_with(path, ".yaml") && !ends_with(path, ".yml")) {
    const auto first = text.find_first_not_of(" \t\r\n");
    json = first != std::string::npos && (text[first] == '{' || text[first] == '[');
  }
  Document doc = json ? parse_json_document(text, path) : parse_yaml_document(text, path);
  if (doc.root.is_null())
    throw InputError(path, 0, "empty document, expected a mapping with `format` and `version`");
  return doc;
}

// ---------------------------------------------------------------------------------
Node::Node(const Document& doc, const Json& value, std::string pointer, std::string name)
    : doc_(&doc), value_(&value), pointer_(std::move(pointer)), name_(std::move(name)) {}

Node Node::root(const Document& doc) { return Node(doc, doc.root, "", ""); }

void Node::fail(const std::string& message) const {
  throw InputError(doc_->file, line(), name_.empty() ? message : "`" + excerpt(name_) + "`: " + message);
}

bool Node::has(const std::string& key) const {
  return value_->is_object() && value_->contains(key);
}

Node Node::at(const std::string& key) const {
  if (!value_->is_object()) fail("expected a mapping, found " + describe_type(*value_));
  const auto it = value_->find(key);
  const std::string child = name_.empty() ? key : name_ + "." + key;
  if (it == value_->end()) {
    throw InputError(doc_->file, line(),
                     "missing field `" + child + "`");
  }
  return Node(*doc_, *it, pointer_ + "/" + pointer_token(key), child);
}

Node Node::at(std::size_t index) const {
  if (!value_->is_array()) fail("expected a list, found " + describe_type(*value_));
  if (index >= value_->size()) fail("has no element " + std::to_string(index));
  return Node(*doc_, (*value_)[index], pointer_ + "/" + std::to_string(index),
              name_ + "[" + std::to_string(index) + "]");
}

std::size_t Node::size() const {
  if (!value_->is_array()) fail("expected a list, found " + describe_type(*value_));
  return value_->size();
}

std::vector<Node> Node::items() const {
  std::vector<Node> out;
  const std::size_t n = size();
  out.reserve(n);
  for (std::size_t k = 0; k < n; ++k) out.push_back(at(k));
  return out;
}

double Node::number() const {
  if (!value_->is_number()) fail("expected a number, found " + describe_type(*value_));
  const double v = value_->get<double>();
  if (!std::isfinite(v)) fail("expected a finite number, found NaN or infinity");
  return v;
}

std::int64_t Node::integer() const {
  if (value_->is_number_integer()) return value_->get<std::int64_t>();
  if (value_->is_number_float()) {
    const double v = value_->get<double>();
    if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 9e15)
      return static_cast<std::int64_t>(v);
  }
  fail("expected a whole number, found " +
       (value_->is_number() ? std::string("a fraction") : describe_type(*value_)));
}

std::string Node::string() const {
  if (!value_->is_string()) fail("expected a string, found " + describe_type(*value_));
  return value_->get<std::string>();
}

bool Node::boolean() const {
  if (!value_->is_boolean()) fail("expected true or false, found " + describe_type(*value_));
  return value_->get<bool>();
}

std::vector<double> Node::numbers() const {
  // Element nodes (their pointers and names) only for the one that is wrong.
  const std::size_t n = size();
  std::vector<double> out;
  out.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Json& v = (*value_)[k];
    const double x = v.is_number() ? v.get<double>() : 0.0;
    if (!v.is_number() || !std::isfinite(x)) at(k).number();  // fails, naming the element
    out.push_back(x);
  }
  return out;
}

std::vector<std::string> Node::strings() const {
  const std::size_t n = size();
  std::vector<std::string> out;
  out.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Json& v = (*value_)[k];
    if (!v.is_string()) at(k).string();  // fails, naming the element
    out.push_back(v.get<std::string>());
  }
  return out;
}

std::string nearest_name(const std::string& word, const std::vector<std::string>& names) {
  auto lower = [](std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  };
  const std::string a = lower(word);
  std::string best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const std::string& name : names) {
    const std::string b = lower(name);
    // d[i][j]: the distance between a's first i and b's first j letters.
    std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
    for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
    for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i)
      for (std::size_t j = 1; j <= b.size(); ++j) {
        d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
        if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    if (d[a.size()][b.size()] < best_distance) {
      best_distance = d[a.size()][b.size()];
      best = name;
    }
  }
  const std::size_t longest = std::max(a.size(), best.size());
  return 3 * best_distance <= longest ? best : std::string();
}

void require_known_fields(const Node& node, const std::vector<std::string>& known, const std::string& what) {
  if (!node.is_object()) return;
  for (const auto& [key, value] : node.json().items()) {
    (void)value;
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string list;
    for (const std::string& k : known)
      if (k != "format" && k != "version") list += (list.empty() ? "" : ", ") + k;
    const std::string near = nearest_name(key, known);
    node.at(key).fail("unknown field in " + what + (near.empty() ? "" : "; did you mean `" + near + "`?") +
                      " (expected " + list + ")");
  }
}

void require_format(const Node& root, const std::string& format, std::int64_t newest_version) {
  if (!root.is_object()) root.fail("expected a mapping with `format: " + format + "`");
  const std::string found = root.at("format").string();
  if (found != format)
    root.at("format").fail("unknown format \"" + excerpt(found) + "\", expected \"" + format + "\"");
  const std::int64_t version = root.at("version").integer();
  if (version > newest_version)
    root.at("version").fail("version " + std::to_string(version) + " is newer than this tsm reads (" +
                            std::to_string(newest_version) + "); upgrade tsm");
  if (version < 1) root.at("version").fail("expected a version of 1 or more");
}

std::string to_json_text(const Json& value) {
  std::string out;
  append_json(out, value, 0);
  out += '\n';
  return out;
}

}  // namespace tsm
