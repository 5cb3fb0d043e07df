#include <slvnav/engine/config_tree.hpp>

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>
#include <yaml-cpp/yaml.h>

#include <boost/filesystem.hpp>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <unordered_map>

namespace slvnav::engine {

namespace fs = boost::filesystem;

const ConfigNode::Entry* ConfigNode::find_entry(const std::string& key) const {
  if (kind != Kind::kMap) return nullptr;
  for (const auto& e : entries)
    if (e.key == key) return &e;
  return nullptr;
}

const ConfigNode* ConfigNode::find(const std::string& key) const {
  const Entry* e = find_entry(key);
  return e ? &e->value : nullptr;
}

void ConfigNode::set(const std::string& key, const Mark& key_mark, ConfigNode value) {
  for (auto& e : entries) {
    if (e.key == key) {
      e.key_mark = key_mark;  // an override points at the line that overrides
      e.value = std::move(value);
      return;
    }
  }
  entries.push_back({key, key_mark, std::move(value)});
}

const char* ConfigNode::kind_name() const {
  switch (kind) {
    case Kind::kNull: return "null";
    case Kind::kScalar: return "a scalar";
    case Kind::kSequence: return "a list";
    case Kind::kMap: return "a map";
  }
  return "?";
}

namespace {

Mark make_mark(const std::shared_ptr<const std::string>& file, const YAML::Mark& m) {
  Mark out;
  out.file = file;
  if (m.line >= 0) {
    out.line = m.line + 1;
    out.column = m.column + 1;
  }
  return out;
}

ConfigNode convert(const YAML::Node& node, const std::shared_ptr<const std::string>& file, Diagnostics& diag) {
  ConfigNode out;
  out.mark = make_mark(file, node.Mark());
  switch (node.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      out.kind = ConfigNode::Kind::kNull;
      break;
    case YAML::NodeType::Scalar:
      out.kind = ConfigNode::Kind::kScalar;
      out.scalar = node.Scalar();
      break;
    case YAML::NodeType::Sequence:
      out.kind = ConfigNode::Kind::kSequence;
      for (const auto& item : node) out.items.push_back(convert(item, file, diag));
      break;
    case YAML::NodeType::Map: {
      out.kind = ConfigNode::Kind::kMap;
      std::vector<ConfigNode> merges;  // YAML merge keys (`<<: *anchor`), applied under the explicit keys
      std::unordered_map<std::string, std::size_t> seen;  // key -> entry: a map of n keys is checked in O(n)
      for (const auto& kv : node) {
        const Mark key_mark = make_mark(file, kv.first.Mark());
        if (!kv.first.IsScalar()) {
          diag.error(key_mark, "map keys must be plain words");
          continue;
        }
        const std::string key = kv.first.Scalar();
        ConfigNode value = convert(kv.second, file, diag);
        if (key == "<<") {
          if (value.is_sequence()) {
            for (auto& v : value.items) merges.push_back(std::move(v));
          } else {
            merges.push_back(std::move(value));
          }
          continue;
        }
        if (const auto first = seen.find(key); first != seen.end()) {
          diag.error(key_mark, "duplicate key '" + key + "' (first given at " +
                                   out.entries[first->second].key_mark.str() + ")");
          continue;
        }
        seen.emplace(key, out.entries.size());
        out.entries.push_back({key, key_mark, std::move(value)});
      }
      for (auto it = merges.rbegin(); it != merges.rend(); ++it) {
        if (!it->is_map()) {
          diag.error(it->mark, "a merge key '<<' needs a map (an anchor such as *sensor)");
          continue;
        }
        out = merge_config(*it, out);
      }
      break;
    }
  }
  return out;
}

/// Thrown by AliasBudget once it has reported why the document is refused: stops the parse there.
struct RefusedDocument {};

/// A pass over the parser's events before the tree is built, because convert() copies every alias (yaml-cpp
/// shares the aliased node): it counts the values of the expanded tree without expanding anything, and refuses an
/// alias inside the anchor it names, which yaml-cpp turns into a node that contains itself (endless recursion).
class AliasBudget final : public YAML::EventHandler {
 public:
  AliasBudget(const std::shared_ptr<const std::string>& file, Diagnostics& diag, std::uint64_t& nodes,
              std::uint64_t max_nodes)
      : file_(file), diag_(diag), nodes_(nodes), max_nodes_(max_nodes) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  // yaml-cpp reports an anchor's name just before the event of the node it names (with the anchor's number).
  void OnAnchor(const YAML::Mark&, const std::string& name) override { pending_name_ = name; }
  void OnNull(const YAML::Mark& m, YAML::anchor_t a) override { leaf(m, a); }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t a, const std::string&) override { leaf(m, a); }
  void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t a, YAML::EmitterStyle::value) override {
    open(m, a);
  }
  void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t a, YAML::EmitterStyle::value) override {
    open(m, a);
  }
  void OnSequenceEnd() override { close(); }
  void OnMapEnd() override { close(); }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t a) override {
    const Anchor& anchor = anchors_[a];  // the parser has refused aliases of undefined anchors already
    if (!anchor.complete) {
      diag_.error(make_mark(file_, m), "the alias '*" + anchor.name + "' is inside the anchor '&" + anchor.name +
                                           "' it refers to (" + anchor.mark.str() +
                                           "): a value that contains itself has no end");
      throw RefusedDocument{};
    }
    add(m, anchor.size, "*" + anchor.name);
  }

 private:
  struct Anchor {
    std::string name;
    Mark mark;
    std::uint64_t size = 0;  ///< values of the anchored node, its own aliases expanded
    bool complete = false;
  };
  struct Open {
    YAML::anchor_t anchor;
    std::uint64_t first;  ///< nodes_ before the collection itself was counted
  };

  void define(const YAML::Mark& m, YAML::anchor_t a) {
    if (a != YAML::NullAnchor) anchors_[a] = Anchor{pending_name_, make_mark(file_, m)};
  }
  void leaf(const YAML::Mark& m, YAML::anchor_t a) {
    define(m, a);
    add(m, 1, "");
    if (a != YAML::NullAnchor) anchors_[a].size = 1, anchors_[a].complete = true;
  }
  void open(const YAML::Mark& m, YAML::anchor_t a) {
    define(m, a);
    stack_.push_back(Open{a, nodes_});
    add(m, 1, "");
  }
  void close() {
    const Open o = stack_.back();
    stack_.pop_back();
    if (o.anchor != YAML::NullAnchor) anchors_[o.anchor].size = nodes_ - o.first, anchors_[o.anchor].complete = true;
  }
  void add(const YAML::Mark& m, std::uint64_t n, const std::string& alias) {
    nodes_ += n;  // no overflow: n is an anchor's size, itself within the limit when it was counted
    if (nodes_ <= max_nodes_) return;
    diag_.error(make_mark(file_, m), "the configuration expands to more than " + std::to_string(max_nodes_) +
                                         " values" + (alias.empty() ? "" : " with the alias '" + alias + "'") +
                                         " (aliases are copied: an alias bomb?); the limit is SLVNAV_MAX_YAML_NODES");
    throw RefusedDocument{};
  }

  std::shared_ptr<const std::string> file_;
  Diagnostics& diag_;
  std::uint64_t& nodes_;
  std::uint64_t max_nodes_;
  std::string pending_name_;
  std::map<YAML::anchor_t, Anchor> anchors_;
  std::vector<Open> stack_;
};

/// `nodes` is the running count of the whole configuration (a file and its includes share one budget).
ConfigNode parse_with_name(const std::string& text, const std::shared_ptr<const std::string>& file,
                           Diagnostics& diag, const ConfigLimits& limits, std::uint64_t& nodes) {
  if (text.size() > limits.max_file_bytes) {
    diag.error(Mark{file, 0, 0}, "the file is larger than " + std::to_string(limits.max_file_bytes) +
                                     " bytes, the limit for a configuration file (SLVNAV_MAX_YAML_BYTES)");
    return {};
  }
  try {
    {
      std::istringstream in(text);
      YAML::Parser parser(in);
      AliasBudget budget(file, diag, nodes, limits.max_nodes);
      parser.HandleNextDocument(budget);  // the first document, as YAML::Load reads
    }
    const YAML::Node root = YAML::Load(text);
    return convert(root, file, diag);
  } catch (const RefusedDocument&) {
  } catch (const YAML::Exception& e) {
    diag.error(make_mark(file, e.mark), "YAML syntax: " + e.msg);
  }
  return {};
}

/// One limit from the environment: a whole number >= 1, or the default when unset.
std::uint64_t limit_from_environment(const char* name, std::uint64_t fallback) {
  const char* env = std::getenv(name);
  if (env == nullptr || *env == '\0') return fallback;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(env, &end, 10);
  if (*env == '-' || end == env || *end != '\0' || errno == ERANGE || v == 0) {
    Diagnostics d;
    d.error(Mark{std::make_shared<const std::string>(name), 0, 0},
            "'" + std::string(env) + "' is not a whole number of at least 1 (the default is " + std::to_string(fallback) + ")");
    throw ConfigError(std::move(d));
  }
  return v;
}

ConfigNode load_recursive(const fs::path& path, Diagnostics& diag, std::set<std::string>& stack,
                          const ConfigLimits& limits, std::uint64_t& nodes) {
  const auto file = std::make_shared<const std::string>(path.string());
  std::ifstream in(path.string(), std::ios::binary);
  if (!in) {
    diag.error(Mark{file, 0, 0}, "cannot read the configuration file");
    return {};
  }
  // At most one byte beyond the limit, so that /dev/zero or a huge file costs no more than the limit.
  std::string text;
  std::vector<char> chunk(64 * 1024);
  while (text.size() <= limits.max_file_bytes && in.read(chunk.data(), static_cast<std::streamsize>(chunk.size())).gcount() > 0)
    text.append(chunk.data(), static_cast<std::size_t>(in.gcount()));
  ConfigNode root = parse_with_name(text, file, diag, limits, nodes);
  if (!root.is_map()) {
    if (!root.is_null() || diag.empty()) diag.error(root.mark.line ? root.mark : Mark{file, 1, 1}, "the file must be a YAML map of keys (schema_version, scenario, methods, ...)");
    return {};
  }
  const ConfigNode::Entry* inc = root.find_entry("include");
  if (inc == nullptr) return root;

  std::vector<const ConfigNode*> paths;
  if (inc->value.is_scalar()) {
    paths.push_back(&inc->value);
  } else if (inc->value.is_sequence()) {
    for (const auto& item : inc->value.items) paths.push_back(&item);
  } else {
    diag.error(inc->value.mark, "include: expected a file path or a list of file paths");
  }
  ConfigNode merged;
  merged.kind = ConfigNode::Kind::kMap;
  merged.mark = root.mark;
  const std::string self = fs::weakly_canonical(path).string();
  stack.insert(self);
  for (const ConfigNode* p : paths) {
    if (!p->is_scalar()) {
      diag.error(p->mark, "include: expected a file path");
      continue;
    }
    fs::path target = fs::path(p->scalar);
    if (target.is_relative()) target = (path.parent_path() / target).lexically_normal();
    const std::string canon = fs::weakly_canonical(target).string();
    if (stack.count(canon)) {
      diag.error(p->mark, "include cycle: '" + p->scalar + "' includes itself");
      continue;
    }
    if (!fs::exists(target)) {
      diag.error(p->mark, "include: file '" + target.string() + "' does not exist");
      continue;
    }
    merged = merge_config(merged, load_recursive(target, diag, stack, limits, nodes));
  }
  stack.erase(self);
  ConfigNode own = root;
  own.entries.erase(std::remove_if(own.entries.begin(), own.entries.end(),
                                   [](const ConfigNode::Entry& e) { return e.key == "include"; }),
                    own.entries.end());
  return merge_config(merged, own);
}

void canonical(const ConfigNode& n, std::ostringstream& os) {
  switch (n.kind) {
    case ConfigNode::Kind::kNull: os << "~"; break;
    case ConfigNode::Kind::kScalar: os << '"' << n.scalar << '"'; break;
    case ConfigNode::Kind::kSequence:
      os << '[';
      for (std::size_t i = 0; i < n.items.size(); ++i) {
        if (i) os << ',';
        canonical(n.items[i], os);
      }
      os << ']';
      break;
    case ConfigNode::Kind::kMap:
      os << '{';
      for (std::size_t i = 0; i < n.entries.size(); ++i) {
        if (i) os << ',';
        os << n.entries[i].key << ':';
        canonical(n.entries[i].value, os);
      }
      os << '}';
      break;
  }
}

}  // namespace

ConfigNode merge_config(const ConfigNode& base, const ConfigNode& overlay) {
  if (!base.is_map() || !overlay.is_map()) return overlay;
  ConfigNode out = base;
  out.mark = overlay.mark;
  for (const auto& e : overlay.entries) {
    const ConfigNode* existing = out.find(e.key);
    if (existing != nullptr && existing->is_map() && e.value.is_map()) {
      out.set(e.key, e.key_mark, merge_config(*existing, e.value));
    } else {
      out.set(e.key, e.key_mark, e.value);
    }
  }
  return out;
}

ConfigLimits config_limits_from_environment() {
  ConfigLimits l;
  l.max_file_bytes = limit_from_environment("SLVNAV_MAX_YAML_BYTES", l.max_file_bytes);
  l.max_nodes = limit_from_environment("SLVNAV_MAX_YAML_NODES", l.max_nodes);
  return l;
}

ConfigNode load_config_file(const std::string& path, Diagnostics& diag, const ConfigLimits& limits) {
  std::set<std::string> stack;
  std::uint64_t nodes = 0;
  return load_recursive(fs::path(path), diag, stack, limits, nodes);
}

ConfigNode parse_config_text(const std::string& text, const std::string& name, Diagnostics& diag,
                             const ConfigLimits& limits) {
  std::uint64_t nodes = 0;
  return parse_with_name(text, std::make_shared<const std::string>(name), diag, limits, nodes);
}

std::string canonical_text(const ConfigNode& node) {
  std::ostringstream os;
  canonical(node, os);
  return os.str();
}

}  // namespace slvnav::engine
