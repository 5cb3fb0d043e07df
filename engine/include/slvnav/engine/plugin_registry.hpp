// slvnav engine: finds plugin libraries, checks their manifests, and creates instances.
//
// Discovery order: folders named in the YAML (`plugin_paths:`), then SLVNAV_PLUGIN_PATH (':'-separated), then the
// folder that belongs to the running program (the build tree's plugins/ next to bin/, or <prefix>/lib/slvnav/plugins
// when installed). Every *.so file found is loaded (RTLD_NOW | RTLD_LOCAL) and trusted only after
//   1. slvnav_plugin_abi() reports this engine's SDK ABI version and manifest size,
//   2. the manifest's build fingerprint (compiler ABI, Eigen version and alignment) equals the engine's,
//   3. every entry is well formed and no type name is offered twice.
// An instance is destroyed by its library's own destroy function, and the library stays loaded while any
// instance created from it lives (the deleter holds a reference to the library).
#pragma once

#include <slvnav/plugin.hpp>
#include <slvnav/register.hpp>

#include <memory>
#include <set>
#include <string>
#include <vector>

namespace boost::dll {
class shared_library;
}

namespace slvnav::engine {

/// A loaded, checked plugin library.
struct PluginLibrary {
  std::string path;
  std::string name;
  std::string version;
  std::shared_ptr<boost::dll::shared_library> handle;
  const abi::Manifest* manifest = nullptr;
};

/// One type offered by a library.
struct PluginType {
  std::string type_name;
  Role role;
  std::string summary;
  const abi::Entry* entry = nullptr;
  std::shared_ptr<PluginLibrary> library;

  const ParamSpec* params() const { return entry->params; }
  std::size_t param_count() const { return entry->param_count; }
  std::size_t input_count() const { return entry->input_count; }
  std::size_t output_count() const { return entry->output_count; }
  const PortDecl& input(std::size_t i) const { return entry->inputs[i]; }
  const PortDecl& output(std::size_t i) const { return entry->outputs[i]; }
};

class PluginRegistry {
 public:
  /// Folders (or single library files) to search, in order.
  void add_search_path(const std::string& path);
  /// The default folders: SLVNAV_PLUGIN_PATH, then the program's own plugin folder.
  void add_default_search_paths();
  const std::vector<std::string>& search_paths() const { return search_paths_; }

  /// Loads every library found. Problems are collected in errors() (each names the file, both values and the
  /// fix); good libraries are still registered.
  void load();
  const std::vector<std::string>& errors() const { return errors_; }
  /// Throws PluginLoadError listing every problem, if there was any.
  void throw_if_errors() const;

  const PluginType* find(const std::string& type_name) const;
  std::vector<const PluginType*> types() const;
  std::vector<std::string> type_names(Role role) const;
  const std::vector<std::shared_ptr<PluginLibrary>>& libraries() const { return libraries_; }

  /// Creates an instance; constructor exceptions become RuntimeError naming `node` and the library.
  std::shared_ptr<Plugin> create(const PluginType& type, const std::string& node) const;
  template <typename T>
  std::shared_ptr<T> create_as(const PluginType& type, const std::string& node) const {
    std::shared_ptr<Plugin> p = create(type, node);
    T* typed = static_cast<T*>(p.get());  // safe: the role was checked against the entry
    return std::shared_ptr<T>(p, typed);
  }

 private:
  void load_file(const std::string& path);
  std::vector<std::string> search_paths_;
  std::vector<std::string> errors_;
  std::vector<std::shared_ptr<PluginLibrary>> libraries_;
  std::vector<PluginType> types_;
  std::set<std::string> loaded_files_;
};

/// Folder of the running executable (for locating its plugin folder).
std::string executable_dir();

}  // namespace slvnav::engine
