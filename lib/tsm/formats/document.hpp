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
  // The 1-based line each value starts on, by the value's address in `root` (the tree
  // is not changed after parsing, and moving a Json moves its children by pointer, so
  // the addresses below the root hold; the root's own line is root_line). A JSON
  // document records every value but the scalars inside lists (a DMP set's numbers:
  // 1.1 million values for 5,000 DMPs, most of the parse); the first question about
  // one of those re-reads `source` recording everything, so an error still names the
  // element's own line. Nothing here builds a string per value.
  mutable std::unordered_map<const Json*, int> lines;
  mutable std::shared_ptr<const std::string> source;  // set while `lines` lacks list scalars
  int root_line = 0;

  Document() = default;
  Document(Document&&) = default;
  Document& operator=(Document&&) = default;
  Document(const Document&) = delete;  // a copy's values would have other addresses
  Document& operator=(const Document&) = delete;

  // Line of `value` (root or a value inside it), or of its nearest ancestor that has one.
  int line_of(const Json& value) const;
  // The field path of `value` for messages: demos[3].query ("" for the root). Found by
  // a search of the tree, so only for messages.
  std::string name_of(const Json& value) const;
};

// Loads a JSON or YAML file ("-" is stdin). `.json` files are parsed as JSON, `.yaml`
// and `.yml` as YAML, anything else by its first character ({ or [ means JSON).
// A syntax error is an InputError with the line.
Document load_document(const std::string& path);
Document parse_json_document(const std::string& text, const std::string& file);
Document parse_yaml_document(const std::string& text, const std::string& file);

// Read access to a document value with errors that name the file, the line and
// the field. Two pointers, cheap to copy; refers into the Document, which must outlive
// it. Its name and line are looked up only when a message needs them.
class Node {
 public:
  Node(const Document& doc, const Json& value) : doc_(&doc), value_(&value) {}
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
  std::string name() const { return doc_->name_of(*value_); }  // e.g. demos[3].query
  int line() const { return doc_->line_of(*value_); }
  const std::string& file() const { return doc_->file; }

  [[noreturn]] void fail(const std::string& message) const;

 private:
  const Document* doc_;
  const Json* value_;
};

// Checks `format` and `version` of a document: an unknown format or a newer version
// is refused with a clear message.
void require_format(const Node& root, const std::string& format, std::int64_t newest_version);
// The root of `doc` after require_format.
Node format_root(const Document& doc, const std::string& format, std::int64_t newest_version);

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
