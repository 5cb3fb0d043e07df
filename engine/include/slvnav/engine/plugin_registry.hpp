// slvnav engine: finds plugin libraries, checks their manifests, and creates instances.
//
// Discovery order: folders named in the YAML (`plugin_paths:`), then SLVNAV_PLUGIN_PATH (':'-separated), then the
// folder that belongs to the running program (the build tree's plugins/ next to bin/, or <prefix>/lib/slvnav/plugins
// when installed). A library is loaded (RTLD_NOW | RTLD_LOCAL) and trusted only after
//   1. slvnav_plugin_abi() reports this engine's SDK ABI version and manifest size,
//   2. the manifest's build fingerprint (compiler ABI, Eigen version and alignment) equals the engine's,
//   3. every entry is well formed and no type name is offered twice.
// An instance is destroyed by its library's own destroy function, and the library stays loaded while any
// instance created from it lives (the deleter holds a reference to the library).
//
// Which libraries are loaded: load() (`slvnav plugins`, the index writer) loads every *.so of every folder.
// load_for(words) (build_plan(), for every run, compare, validate and time-offset) loads only what the file can use:
// from a folder with a current plugin index, the libraries offering a type named among `words` (every scalar of the
// YAML file); from any other folder, every *.so as load() does. Loading a library costs its own relocations and,
// for the image plugin, OpenCV's dependencies, among them libquadmath, whose printf hooks put every later printf
// call of the process on glibc's slow path.
//
// The plugin index, `slvnav_plugins.index` in a plugin folder, is written by write_plugin_index() (`slvnav plugins
// --write-index DIR`): the build runs it on build/plugins once the plugins are built (target slvnav_plugin_index),
// `cmake --install` on the installed folder. It lists each library's file name, size, modification time (ns), name,
// version and types, with the engine's SDK ABI and build fingerprint. It is current only when the engine's ABI and
// fingerprint match and it names exactly the folder's *.so files, each with its size and time unchanged; otherwise
// (missing, stale, unreadable, another engine's) the folder is loaded whole, so a stale index costs time, never a
// type or an error. A library in the index that is not loaded is still known: its types count for
// type_names() (the "available types" of an error message), for duplicate-type errors, and known_libraries()
// lists it (summary.json).
#pragma once

#include <slvnav/plugin.hpp>
#include <slvnav/register.hpp>

#include <memory>
#include <optional>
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
  /// Its record for the supervisor (supervisor.hpp: PluginCallScope), -1 when not supervised.
  int identity = -1;

  const ParamSpec* params() const { return entry->params; }
  std::size_t param_count() const { return entry->param_count; }
  std::size_t input_count() const { return entry->input_count; }
  std::size_t output_count() const { return entry->output_count; }
  const PortDecl& input(std::size_t i) const { return entry->inputs[i]; }
  const PortDecl& output(std::size_t i) const { return entry->outputs[i]; }
};

/// A plugin library found on the search path, in discovery order: loaded, or known from a plugin index only.
struct KnownLibrary {
  std::string path;  ///< canonical path of the .so file
  std::string name;
  std::string version;
  bool loaded = false;
};

/// File name of the plugin index in a plugin folder.
inline constexpr const char* kPluginIndexFile = "slvnav_plugins.index";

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
  /// Loads what a configuration can use: from folders with a current plugin index, only the libraries offering a
  /// type in `wanted` (the others become known_libraries() and type_names() without being loaded); every other
  /// folder or file whole, as load(). Called by build_plan() with every scalar of the YAML file. Call load() or
  /// load_for() once per registry: a library left unloaded here is not loaded by a later call.
  void load_for(const std::set<std::string>& wanted);
  const std::vector<std::string>& errors() const { return errors_; }
  /// Throws PluginLoadError listing every problem, if there was any.
  void throw_if_errors() const;

  const PluginType* find(const std::string& type_name) const;
  std::vector<const PluginType*> types() const;
  std::vector<std::string> type_names(Role role) const;
  /// The loaded libraries, in load order.
  const std::vector<std::shared_ptr<PluginLibrary>>& libraries() const { return libraries_; }
  /// Every library found, loaded or known from an index, in discovery order (as load() would have loaded them).
  const std::vector<KnownLibrary>& known_libraries() const { return known_; }

  /// Creates an instance; constructor exceptions become RuntimeError naming `node` and the library. The
  /// constructor and the destructor run inside a PluginCallScope ("create", "destroy").
  std::shared_ptr<Plugin> create(const PluginType& type, const std::string& node) const;
  template <typename T>
  std::shared_ptr<T> create_as(const PluginType& type, const std::string& node) const {
    std::shared_ptr<Plugin> p = create(type, node);
    T* typed = static_cast<T*>(p.get());  // safe: the role was checked against the entry
    return std::shared_ptr<T>(p, typed);
  }

 private:
  /// One library line of a plugin index with its types.
  struct IndexedLibrary {
    std::string file, name, version;
    std::int64_t size = 0, mtime_ns = 0;
    std::vector<std::pair<Role, std::string>> types;
  };
  struct UnloadedType {
    std::string type_name;
    Role role;
    std::string library_path;
  };
  void load_search_paths(const std::set<std::string>* wanted);
  /// The folder's *.so files, sorted (the load order).
  static std::vector<std::string> plugin_files(const std::string& folder);
  /// The folder's index when it is current for exactly `files` (see the file comment), else nothing.
  static std::optional<std::vector<IndexedLibrary>> read_current_index(const std::string& folder,
                                                                        const std::vector<std::string>& files);
  void load_cataloged(const std::string& path);  ///< load_file() and, if it was accepted, known_libraries()
  void add_unloaded(const std::string& path, const IndexedLibrary& lib);
  void check_unloaded_duplicates();
  void load_file(const std::string& path);
  std::vector<std::string> search_paths_;
  std::vector<std::string> errors_;
  std::vector<std::shared_ptr<PluginLibrary>> libraries_;
  std::vector<PluginType> types_;
  std::set<std::string> loaded_files_;
  std::vector<KnownLibrary> known_;
  std::vector<UnloadedType> unloaded_types_;
};

/// Writes the plugin index of `folder` (kPluginIndexFile, replaced atomically) from every library in it. Called by
/// `slvnav plugins --write-index DIR` (the build and `cmake --install` run it). Throws PluginLoadError when a
/// library there does not load (an index never lists a broken library), RuntimeError when the file cannot be
/// written.
void write_plugin_index(const std::string& folder);

/// Folder of the running executable (for locating its plugin folder).
std::string executable_dir();

}  // namespace slvnav::engine
