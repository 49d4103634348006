// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/document.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <limits>
#include <cmath>
#include <map>
#include <filesystem>
#include <iterator>

#include <yaml-cpp/yaml.h>

#include "tsm/base/errors.hpp"
#include "tsm/base/text.hpp"
#include "tsm/formats/text_file.hpp"

namespace tsm {

namespace {

// The lines of a document's values in the order a parser meets them: preorder, the
// order of the finished tree (ordered_json keeps insertion order, and duplicate keys
// are refused). 0: no line known. With `list_scalars` false, the scalars inside lists
// are not in it.
struct LineOrder {
  std::vector<int> lines;
  bool list_scalars = true;
};

// The index-th value of a list or a mapping (ordered_map is a vector underneath).
const Json& child_at(const Json& parent, std::size_t index) {
  if (parent.is_array()) return parent.get_ref<const Json::array_t&>()[index];
  return (parent.get_ref<const Json::object_t&>().begin() + static_cast<std::ptrdiff_t>(index))->second;
}

// The values below `root` in preorder, iteratively (as the parsers are): enter(parent,
// child) for each, which returns false to end the walk; leave() as each list or
// mapping below the root is done.
template <class Enter, class Leave>
void preorder(const Json& root, Enter enter, Leave leave) {
  std::vector<std::pair<const Json*, std::size_t>> stack;  // container, its next child
  if (root.is_structured()) stack.emplace_back(&root, 0);
  while (!stack.empty()) {
    auto& [parent, index] = stack.back();
    if (index >= parent->size()) {
      stack.pop_back();
      if (!stack.empty()) leave();
      continue;
    }
    const Json& child = child_at(*parent, index++);
    if (!enter(*parent, child)) return;
    if (child.is_structured()) stack.emplace_back(&child, 0);
  }
}

// Gives each value of `root` its line from `order` (the same tree, walked in preorder)
// in `lines`; returns the root's.
int assign_lines(const Json& root, const LineOrder& order, std::unordered_map<const Json*, int>& lines) {
  std::size_t next = 0;
  auto take = [&]() { return next < order.lines.size() ? order.lines[next++] : 0; };
  const int root_line = take();
  preorder(
      root,
      [&](const Json& parent, const Json& child) {
        if (child.is_structured() || order.list_scalars || !parent.is_array()) {
          const int line = take();
          if (line > 0) lines[&child] = line;
        }
        return true;
      },
      [] {});
  return root_line;
}

// The chain of values from `root` down to `target` (both included), or empty when
// `target` is not in the tree.
std::vector<const Json*> path_to(const Json& root, const Json* target) {
  std::vector<const Json*> path{&root};
  if (&root == target) return path;
  bool found = false;
  preorder(
      root,
      [&](const Json&, const Json& child) {
        if (&child == target) {
          path.push_back(&child);
          found = true;
          return false;
        }
        if (child.is_structured()) path.push_back(&child);
        return true;
      },
      [&] { path.pop_back(); });
  if (!found) return {};
  return path;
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
// JSON: nlohmann's parser (RFC 8259, UTF-8 validated, iterative), driven through its
// SAX interface over an input that counts lines, so every value gets the line it
// starts on; nlohmann's DOM parser does not keep positions.

// Reading position: the line, and the line of the last character that is not
// whitespace. A token's last character is on the token's line, and the one character
// the lexer reads past a number is either whitespace or on the same line, so at each
// SAX event `token_line` is the line of the token just read.
struct LineCount {
  int line = 1, token_line = 1;
};

class CountingIterator {
 public:
  using iterator_category = std::forward_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;
  CountingIterator(const char* at, LineCount* count) : at_(at), count_(count) {}
  reference operator*() const { return *at_; }
  CountingIterator& operator++() {
    if (*at_ == '\n') ++count_->line;
    else if (*at_ != ' ' && *at_ != '\t' && *at_ != '\r') count_->token_line = count_->line;
    ++at_;
    return *this;
  }
  CountingIterator operator++(int) {
    CountingIterator before = *this;
    ++*this;
    return before;
  }
  bool operator==(const CountingIterator& o) const { return at_ == o.at_; }
  bool operator!=(const CountingIterator& o) const { return at_ != o.at_; }

 private:
  const char* at_;
  LineCount* count_;
};

class JsonParser {
 public:
  // `list_scalar_lines`: record the lines of scalars inside lists too (Document::lines).
  JsonParser(const std::string& text, Document& doc, bool list_scalar_lines)
      : s_(text), doc_(doc) {
    order_.list_scalars = list_scalar_lines;
  }

  const LineOrder& order() const { return order_; }

  Json parse() {
    CountingIterator first(s_.data(), &count_), last(s_.data() + s_.size(), &count_);
    Json::sax_parse(first, last, this);
    return std::move(root_);
  }

  // The SAX interface (nlohmann::json_sax).
  bool null() { return value(Json(nullptr)); }
  bool boolean(bool v) { return value(Json(v)); }
  bool number_integer(std::int64_t v) { return value(Json(v)); }
  bool number_unsigned(std::uint64_t v) {
    if (v <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      return value(Json(static_cast<std::int64_t>(v)));
    return value(Json(static_cast<double>(v)));  // beyond int64: a double, as any other number
  }
  bool number_float(double v, const std::string& text) {
    if (!std::isfinite(v)) fail(count_.token_line, "number out of range: " + text);
    return value(Json(v));
  }
  bool string(std::string& v) { return value(Json(std::move(v))); }
  bool binary(Json::binary_t&) { return value(Json()); }  // not produced by the JSON format
  bool start_object(std::size_t) { return open(Json::object()); }
  bool start_array(std::size_t) {
    open(Json::array());
    if (buffers_.size() < stack_.size()) buffers_.resize(stack_.size());
    return true;
  }
  bool end_object() { return close(); }
  bool end_array() {
    // The elements gathered in this depth's buffer (reused, so lists of any length
    // cost no regrowth) move into the list at its exact size.
    std::vector<Json>& buffer = buffers_[stack_.size() - 1];
    Json::array_t& array = stack_.back().value->get_ref<Json::array_t&>();
    array.reserve(buffer.size());
    std::move(buffer.begin(), buffer.end(), std::back_inserter(array));
    buffer.clear();
    return close();
  }
  bool key(std::string& k) {
    Json& object = *stack_.back().value;
    if (object.contains(k)) fail(count_.token_line, "duplicate key \"" + excerpt(k) + "\"");
    stack_.back().key = std::move(k);
    return true;
  }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception& e) {
    // "[json.exception.parse_error.101] parse error at line 3, column 7: syntax error
    // while parsing value - unexpected ']'; ...": what follows the position.
    std::string what = e.what();
    const std::size_t colon = what.find(": ");
    if (colon != std::string::npos) what.erase(0, colon + 2);
    else if (what.rfind("[json.exception.", 0) == 0 && what.find("] ") != std::string::npos)
      what.erase(0, what.find("] ") + 2);  // "[json.exception.out_of_range.406] number overflow ..."
    if (what.rfind("syntax error ", 0) == 0) what.erase(0, 13);  // "JSON syntax error while parsing ..."
    // What nlohmann quotes of the input ("last read: '...'") may hold any bytes: as excerpt shows them.
    const std::size_t quoted = what.find("last read: '");
    if (quoted != std::string::npos) {
      const std::size_t begin = quoted + 12, end = what.rfind('\'');
      if (end != std::string::npos && end >= begin)
        what = what.substr(0, quoted) + "last read: " + excerpt(what.substr(begin, end - begin)) + what.substr(end + 1);
    }
    // The line of the character the error was found at (the last one read).
    const std::size_t at = std::min(position, s_.size());
    const int line = 1 + static_cast<int>(std::count(s_.begin(), s_.begin() + static_cast<std::ptrdiff_t>(at ? at - 1 : 0), '\n'));
    if (s_.find_first_not_of(" \t\r\n") == std::string::npos) fail(line, "empty document, expected a JSON value");
    throw InputError(doc_.file, line, "JSON syntax error" + (what.rfind("while parsing", 0) == 0 ? " " + what : ": " + what));
  }

 private:
  struct Frame {
    Json* value;
    std::string key;
  };

  [[noreturn]] void fail(int line, const std::string& message) {
    throw InputError(doc_.file, line, "JSON syntax error: " + message);
  }

  // Where the next value goes, with its line recorded in order.
  Json* place(Json&& v) {
    if (stack_.empty()) {
      order_.lines.push_back(count_.token_line);
      root_ = std::move(v);
      return &root_;
    }
    Frame& top = stack_.back();
    if (top.value->is_object()) {
      order_.lines.push_back(count_.token_line);
      return &((*top.value)[std::move(top.key)] = std::move(v));
    }
    if (order_.list_scalars || v.is_structured()) order_.lines.push_back(count_.token_line);
    // (Into this depth's buffer, whose end the list gets: a container open here keeps
    // its place, since nothing joins this buffer until it closes.)
    std::vector<Json>& buffer = buffers_[stack_.size() - 1];
    buffer.push_back(std::move(v));
    return &buffer.back();
  }
  bool value(Json&& v) {
    place(std::move(v));
    return true;
  }
  bool open(Json&& v) {
    if (stack_.size() >= 512) fail(count_.token_line, "nesting deeper than 512 levels");
    Json* at = place(std::move(v));
    stack_.push_back({at, {}});
    return true;
  }
  bool close() {
    stack_.pop_back();
    return true;
  }

  const std::string& s_;
  Document& doc_;
  LineOrder order_;
  LineCount count_;
  Json root_;
  std::vector<Frame> stack_;
  std::vector<std::vector<Json>> buffers_;  // per depth: the elements of the list open there
};


// ---------------------------------------------------------------------------------
// YAML: yaml-cpp parses; plain scalars are resolved by the YAML 1.2 core schema.
// The YAML 1.2 core schema's scalar forms, by plain scanning (no regex):
// [-+]?[0-9]+ (int), [-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)? (float).
bool one_of(const std::string& text, std::initializer_list<const char*> words) {
  for (const char* w : words)
    if (text == w) return true;
  return false;
}
std::size_t digits_from(const std::string& text, std::size_t i) {
  while (i < text.size() && text[i] >= '0' && text[i] <= '9') ++i;
  return i;
}
bool core_int(const std::string& text) {
  const std::size_t start = !text.empty() && (text[0] == '-' || text[0] == '+') ? 1 : 0;
  const std::size_t end = digits_from(text, start);
  return end > start && end == text.size();
}
bool core_float(const std::string& text) {
  std::size_t i = !text.empty() && (text[0] == '-' || text[0] == '+') ? 1 : 0;
  const std::size_t integer_end = digits_from(text, i);
  const bool integer = integer_end > i;
  i = integer_end;
  if (i < text.size() && text[i] == '.') {
    const std::size_t fraction_end = digits_from(text, i + 1);
    if (!integer && fraction_end == i + 1) return false;  // "." alone, or "-."
    i = fraction_end;
  } else if (!integer) {
    return false;
  }
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < text.size() && (text[i] == '-' || text[i] == '+')) ++i;
    const std::size_t exponent_end = digits_from(text, i);
    if (exponent_end == i) return false;
    i = exponent_end;
  }
  return i == text.size();
}

Json yaml_scalar(const YAML::Node& node) {
  const std::string& text = node.Scalar();
  if (node.Tag() == "!") return Json(text);  // quoted: always a string
  if (one_of(text, {"~", "null", "Null", "NULL", ""})) return Json(nullptr);
  if (one_of(text, {"true", "True", "TRUE"})) return Json(true);
  if (one_of(text, {"false", "False", "FALSE"})) return Json(false);
  const char* first = text.data() + (text[0] == '+' ? 1 : 0);
  const char* last = text.data() + text.size();
  const bool integer = core_int(text);
  if (integer) {
    std::int64_t v = 0;
    const auto r = std::from_chars(first, last, v);
    if (r.ec == std::errc() && r.ptr == last) return Json(v);
  }
  if (integer || core_float(text)) {
    // (from_chars reads "1." and ".5" as strtod does; a value beyond a double stays text.)
    double d = 0;
    const auto r = std::from_chars(first, last, d);
    if (r.ec == std::errc() && r.ptr == last) return Json(d);
  }
  if (one_of(text, {".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF"})) return Json(HUGE_VAL);
  if (one_of(text, {"-.inf", "-.Inf", "-.INF"})) return Json(-HUGE_VAL);
  if (one_of(text, {".nan", ".NaN", ".NAN"})) return Json(std::nan(""));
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

Json from_yaml(const YAML::Node& node, LineOrder& order, Document& doc, int depth) {
  if (depth > 512) throw InputError(doc.file, node.Mark().line + 1, "nesting deeper than 512 levels");
  order.lines.push_back(node.Mark().line >= 0 ? node.Mark().line + 1 : 0);
  switch (node.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      return Json(nullptr);
    case YAML::NodeType::Scalar:
      return yaml_scalar(node);
    case YAML::NodeType::Sequence: {
      Json out = Json::array();
      for (std::size_t k = 0; k < node.size(); ++k)
        out.push_back(from_yaml(node[k], order, doc, depth + 1));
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
        out[key] = from_yaml(kv.second, order, doc, depth + 1);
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

int Document::line_of(const Json& value) const {
  if (&value == &root) return root_line;
  if (const auto it = lines.find(&value); it != lines.end()) return it->second;
  if (source) {
    // A scalar inside a list, perhaps: read the text again for every value's line.
    Document full;
    full.file = file;
    JsonParser parser(*source, full, true);
    parser.parse();
    lines.clear();
    assign_lines(root, parser.order(), lines);
    source.reset();
    if (const auto it = lines.find(&value); it != lines.end()) return it->second;
  }
  // No line of its own (a YAML value without a mark): its nearest ancestor's.
  const std::vector<const Json*> path = path_to(root, &value);
  for (auto it = path.rbegin(); it != path.rend(); ++it) {
    if (*it == &root) return root_line;
    if (const auto found = lines.find(*it); found != lines.end()) return found->second;
  }
  return 0;
}

std::string Document::name_of(const Json& value) const {
  const std::vector<const Json*> path = path_to(root, &value);
  std::string name;
  for (std::size_t k = 1; k < path.size(); ++k) {
    const Json& parent = *path[k - 1];
    if (parent.is_array()) {
      name += "[" + std::to_string(path[k] - &parent[0]) + "]";
    } else {
      for (auto it = parent.begin(); it != parent.end(); ++it)
        if (&it.value() == path[k]) {
          name += (name.empty() ? "" : ".") + it.key();
          break;
        }
    }
  }
  return name;
}

namespace {
// The text is kept (moved, not copied) for the list scalars' lines, should one be asked.
// What no parser should meet: a NUL byte (binary data, or UTF-16 text), and brackets or
// braces nested deeper than 512 levels (the readers' limit, said before a parser
// recurses into them), each at its line and column. Quotes and # comments (YAML) are
// skipped for the nesting.
static void check_document_text(const std::string& text, const std::string& file, bool yaml) {
  refuse_nul_bytes(text, file);
  int depth = 0;
  char quote = 0;
  for (std::size_t k = 0; k < text.size(); ++k) {
    const char c = text[k];
    if (quote) {
      if (c == '\\' && quote == '"') ++k;
      else if (c == quote) quote = 0;
      continue;
    }
    if (c == '"' || (yaml && c == '\'' && (k == 0 || !std::isalnum(static_cast<unsigned char>(text[k - 1]))))) {
      quote = c;
    } else if (yaml && c == '#' && (k == 0 || text[k - 1] == ' ' || text[k - 1] == '\n')) {
      while (k < text.size() && text[k] != '\n') ++k;
    } else if (c == '[' || c == '{') {
      if (++depth > 512) {
        const auto [line, column] = line_and_column(text, k);
        throw InputError(file, line, "nesting deeper than 512 levels (column " + std::to_string(column) +
                                         "): expected a tsm document, whose values nest a few levels deep");
      }
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
}

Document parse_json_text(std::shared_ptr<const std::string> text, const std::string& file) {
  check_document_text(*text, file, false);
  Document doc;
  doc.file = file;
  JsonParser parser(*text, doc, false);
  doc.root = parser.parse();
  doc.root_line = assign_lines(doc.root, parser.order(), doc.lines);
  doc.source = std::move(text);
  return doc;
}
}  // namespace

Document parse_json_document(const std::string& text, const std::string& file) {
  return parse_json_text(std::make_shared<const std::string>(text), file);
}

Document parse_yaml_document(const std::string& text, const std::string& file) {
  check_document_text(text, file, true);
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
  LineOrder order;
  doc.root = from_yaml(node, order, doc, 0);
  doc.root_line = assign_lines(doc.root, order, doc.lines);
  return doc;
}

Document load_document(const std::string& path) {
  std::string text = read_text_file(path);
  bool json = ends_with(path, ".json");
  if (!json && !ends_with(path, ".yaml") && !ends_with(path, ".yml")) {
    const auto first = text.find_first_not_of(" \t\r\n");
    json = first != std::string::npos && (text[first] == '{' || text[first] == '[');
  }
  Document doc = json ? parse_json_text(std::make_shared<const std::string>(std::move(text)), path)
                      : parse_yaml_document(text, path);
  if (doc.root.is_null())
    throw InputError(path, 0, "empty document, expected a mapping with `format` and `version`");
  return doc;
}

// ---------------------------------------------------------------------------------
Node Node::root(const Document& doc) { return Node(doc, doc.root); }

void Node::fail(const std::string& message) const {
  const std::string here = name();
  throw InputError(doc_->file, line(), here.empty() ? message : "`" + excerpt(here) + "`: " + message);
}

bool Node::has(const std::string& key) const {
  return value_->is_object() && value_->contains(key);
}

Node Node::at(const std::string& key) const {
  if (!value_->is_object()) fail("expected a mapping, found " + describe_type(*value_));
  const auto it = value_->find(key);
  if (it == value_->end()) {
    const std::string here = name();
    throw InputError(doc_->file, line(), "missing field `" + (here.empty() ? key : here + "." + key) + "`");
  }
  return Node(*doc_, *it);
}

Node Node::at(std::size_t index) const {
  if (!value_->is_array()) fail("expected a list, found " + describe_type(*value_));
  if (index >= value_->size()) fail("has no element " + std::to_string(index));
  return Node(*doc_, (*value_)[index]);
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
  // An element's node only for the one that is wrong.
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

Node format_root(const Document& doc, const std::string& format, std::int64_t newest_version) {
  const Node root = Node::root(doc);
  require_format(root, format, newest_version);
  return root;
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
