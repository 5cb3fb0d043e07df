// slvnav engine: a YAML document as a small tree that remembers where every value came from.
//
// yaml-cpp is used only to parse; the tree keeps file:line:col for every key and value, so that merged
// configurations (include:, YAML merge keys `<<:`, method inheritance) still point at the line a user wrote.
#pragma once

#include <slvnav/engine/errors.hpp>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace slvnav::engine {

struct ConfigNode {
  enum class Kind { kNull, kScalar, kSequence, kMap };
  struct Entry;

  Kind kind = Kind::kNull;
  std::string scalar;              ///< kScalar: the text as written (unquoted)
  std::vector<ConfigNode> items;   ///< kSequence
  std::vector<Entry> entries;      ///< kMap, in file order, keys unique
  Mark mark;

  bool is_map() const { return kind == Kind::kMap; }
  bool is_scalar() const { return kind == Kind::kScalar; }
  bool is_sequence() const { return kind == Kind::kSequence; }
  bool is_null() const { return kind == Kind::kNull; }
  /// Map lookup; nullptr when absent or when this is not a map.
  const ConfigNode* find(const std::string& key) const;
  const Entry* find_entry(const std::string& key) const;
  /// Replace or append a map entry (used by merging).
  void set(const std::string& key, const Mark& key_mark, ConfigNode value);
  const char* kind_name() const;
};

struct ConfigNode::Entry {
  std::string key;
  Mark key_mark;
  ConfigNode value;
};

/// What reading one configuration (a file with its includes) may cost, so that a hostile or broken file is refused
/// before it takes the machine's memory. YAML aliases share a node in yaml-cpp but become copies in the tree: ten
/// anchors of nine aliases each (0.6 KB) expand to 9^10 nodes. No real configuration comes near either default
/// (the largest shipped one, config/euroc/v1_01_compare.yaml, has fewer than 2000 values and 10 KB).
struct ConfigLimits {
  std::uint64_t max_file_bytes = 16u << 20;  ///< per file; SLVNAV_MAX_YAML_BYTES
  std::uint64_t max_nodes = 1000000;         ///< values in the tree with every alias expanded, over all includes;
                                             ///< SLVNAV_MAX_YAML_NODES
};

/// The defaults above, or the environment's SLVNAV_MAX_YAML_BYTES / SLVNAV_MAX_YAML_NODES (whole numbers >= 1);
/// a malformed value is a configuration error (ConfigError naming the variable).
ConfigLimits config_limits_from_environment();

/// Parses a YAML file into a tree. YAML syntax errors, duplicate keys and unreadable files are added to `diag`
/// (the result is then a null node). A top-level `include:` (a path or a list of paths, relative to the file)
/// is loaded first and deep-merged under the including file, whose own keys win. A file larger than the limit, an
/// alias inside the anchor it names (a structure that contains itself) and aliases expanding beyond the limit are
/// errors at their file:line:col, found before anything is expanded.
ConfigNode load_config_file(const std::string& path, Diagnostics& diag,
                            const ConfigLimits& limits = config_limits_from_environment());

/// Parses YAML text (for tests and embedded defaults); `name` stands in for the file name in marks.
ConfigNode parse_config_text(const std::string& text, const std::string& name, Diagnostics& diag,
                             const ConfigLimits& limits = ConfigLimits{});

/// Deep merge: maps merge key by key (overlay wins), anything else is replaced by the overlay.
ConfigNode merge_config(const ConfigNode& base, const ConfigNode& overlay);

/// Deterministic text form of a tree (for hashing and for `summary.json`).
std::string canonical_text(const ConfigNode& node);

}  // namespace slvnav::engine
