#include <slvnav/engine/config_tree.hpp>

#include <yaml-cpp/yaml.h>

#include <boost/filesystem.hpp>

#include <fstream>
#include <memory>
#include <set>
#include <sstream>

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
        if (out.find_entry(key) != nullptr) {
          diag.error(key_mark, "duplicate key '" + key + "' (first given at " + out.find_entry(key)->key_mark.str() + ")");
          continue;
        }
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

ConfigNode parse_with_name(const std::string& text, const std::shared_ptr<const std::string>& file,
                           Diagnostics& diag) {
  try {
    const YAML::Node root = YAML::Load(text);
    return convert(root, file, diag);
  } catch (const YAML::Exception& e) {
    diag.error(make_mark(file, e.mark), "YAML syntax: " + e.msg);
  }
  return {};
}

ConfigNode load_recursive(const fs::path& path, Diagnostics& diag, std::set<std::string>& stack) {
  const auto file = std::make_shared<const std::string>(path.string());
  std::ifstream in(path.string(), std::ios::binary);
  if (!in) {
    diag.error(Mark{file, 0, 0}, "cannot read the configuration file");
    return {};
  }
  std::stringstream ss;
  ss << in.rdbuf();
  ConfigNode root = parse_with_name(ss.str(), file, diag);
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
    merged = merge_config(merged, load_recursive(target, diag, stack));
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

ConfigNode load_config_file(const std::string& path, Diagnostics& diag) {
  std::set<std::string> stack;
  return load_recursive(fs::path(path), diag, stack);
}

ConfigNode parse_config_text(const std::string& text, const std::string& name, Diagnostics& diag) {
  return parse_with_name(text, std::make_shared<const std::string>(name), diag);
}

std::string canonical_text(const ConfigNode& node) {
  std::ostringstream os;
  canonical(node, os);
  return os.str();
}

}  // namespace slvnav::engine
