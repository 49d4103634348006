// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// One document type for every JSON or YAML file a person writes or a tool reads:
// the value tree plus the line each value starts on, so that a reader can say
// FILE:LINE for a bad field whichever syntax the file used.
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

namespace tsm {

using Json = nlohmann::ordered_json;

struct Document {
  std::string file;                              // the path, for messages
  Json root;
  // JSON pointer -> 1-based line. A JSON document records every value but the
  // scalars inside lists (a DMP set's numbers: 1.1 million entries for 5,000 DMPs,
  // most of the parse); the first question about one of those re-reads `source`
  // recording everything, so an error still names the element's own line.
  mutable std::unordered_map<std::string, int> lines;
  mutable std::shared_ptr<const std::string> source;  // set while `lines` lacks list scalars

  // Line of the value at `pointer`, or of its nearest ancestor that has one.
  int line_of(const std::string& pointer) const;
};

// Loads a JSON or YAML file ("-" is stdin). `.json` files are parsed as JSON, `.yaml`
// and `.yml` as YAML, anything else by its first character ({ or [ means JSON).
// A syntax error is an InputError with the line.
Document load_document(const std::string& path);
Document parse_json_document(const std::string& text, const std::string& file);
Document parse_yaml_document(const std::string& text, const std::string& file);

// Read access to a document value with errors that name the file, the line and
// the field. Cheap to copy; refers into the Document, which must outlive it.
class Node {
 public:
  Node(const Document& doc, const Json& value, std::string pointer, std::string name);
  static Node root(const Document& doc);

  bool has(const std::string& key) const;
  Node at(const std::string& key) const;        // a required field
  Node at(std::size_t index) const;
  std::size_t size() const;                     // of an array (error otherwise)
  std::vector<Node> items() const;              // the elements of an array

  double number() const;                        // finite
  std::int64_t integer() const;
  std::string string() const;
  bool boolean() const;
  std::vector<double> numbers() const;          // an array of finite numbers
  std::vector<std::string> strings() const;

  bool is_object() const { return value_->is_object(); }
  bool is_array() const { return value_->is_array(); }
  const Json& json() const { return *value_; }
  const std::string& name() const { return name_; }
  int line() const { return doc_->line_of(pointer_); }
  const std::string& file() const { return doc_->file; }

  [[noreturn]] void fail(const std::string& message) const;

 private:
  const Document* doc_;
  const Json* value_;
  std::string pointer_;
  std::string name_;  // e.g. demos[3].query, for messages
};

// Checks `format` and `version` of a document: an unknown format or a newer version
// is refused with a clear message.
void require_format(const Node& root, const std::string& format, std::int64_t newest_version);

// Every key of the mapping `node` is one of `known`. Otherwise the error stands at
// the unknown key's line, says what the mapping is (`what`, e.g. "a dataset
// manifest"), suggests the known key nearest in spelling when there is one ("did you
// mean `query_names`?") and lists the known keys (all but format and version).
void require_known_fields(const Node& node, const std::vector<std::string>& known, const std::string& what);

// The name in `names` nearest to `word` in spelling (case-insensitive optimal string
// alignment distance: insertions, deletions, substitutions and swaps of neighbours),
// or "" when even that one differs in more than a third of the letters.
std::string nearest_name(const std::string& word, const std::vector<std::string>& names);

// Serializes a document as JSON: two-space indent, arrays of numbers on one line,
// numbers in shortest round-trip form. Ends with a newline.
std::string to_json_text(const Json& value);

}  // namespace tsm
