#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/plugin_registry.hpp>
#include <slvnav/engine/supervisor.hpp>

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <boost/filesystem.hpp>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

namespace slvnav::engine {

namespace fs = boost::filesystem;

namespace {

/// The engine's own size table (register.hpp, SLVNAV_ABI_STRUCTS), compared element by element with a library's.
constexpr std::uint32_t kEngineStructSizes[] = {SLVNAV_ABI_STRUCTS(SLVNAV_ABI_STRUCT_SIZE)};
static_assert(sizeof(kEngineStructSizes) / sizeof(kEngineStructSizes[0]) == abi::kStructCount);

/// Why a library's struct-size table differs from the engine's (one clause per struct), or "" when it agrees.
/// Called once the Manifest's own size is known to agree, before any other part of the library is read.
std::string struct_size_mismatches(const abi::Manifest& m) {
  if (m.struct_size_count != abi::kStructCount || m.struct_sizes == nullptr)
    return "its struct-size table has " + std::to_string(m.struct_sizes ? m.struct_size_count : 0) +
           " entries, this engine's " + std::to_string(abi::kStructCount);
  std::string out;
  for (std::uint32_t i = 0; i < abi::kStructCount; ++i) {
    if (m.struct_sizes[i] == kEngineStructSizes[i]) continue;
    out += std::string(out.empty() ? "" : "; ") + "struct " + abi::kStructNames[i] + " is " +
           std::to_string(m.struct_sizes[i]) + " bytes in the plugin, " + std::to_string(kEngineStructSizes[i]) +
           " bytes in this engine";
  }
  return out;
}

/// What in an entry's parameter or port declarations has no name ("parameter 2 (of 5) without a name"), or "".
std::string unnamed_declaration(const abi::Entry& e) {
  auto unnamed = [](const char* name) { return name == nullptr || *name == '\0'; };
  for (std::uint32_t k = 0; k < e.param_count; ++k)
    if (unnamed(e.params[k].name))
      return "parameter " + std::to_string(k) + " (of " + std::to_string(e.param_count) + ") without a name";
  for (std::uint32_t k = 0; k < e.input_count; ++k)
    if (unnamed(e.inputs[k].name)) return "input port " + std::to_string(k) + " without a name";
  for (std::uint32_t k = 0; k < e.output_count; ++k)
    if (unnamed(e.outputs[k].name)) return "output port " + std::to_string(k) + " without a name";
  return "";
}

}  // namespace

std::string executable_dir() {
  boost::system::error_code ec;
  const fs::path p = boost::dll::program_location(ec);
  return ec ? std::string() : p.parent_path().string();
}

void PluginRegistry::add_search_path(const std::string& path) {
  if (!path.empty()) search_paths_.push_back(path);
}

void PluginRegistry::add_default_search_paths() {
  if (const char* env = std::getenv("SLVNAV_PLUGIN_PATH")) {
    std::string s = env;
    std::size_t start = 0;
    while (start <= s.size()) {
      const std::size_t end = s.find(':', start);
      add_search_path(s.substr(start, end == std::string::npos ? std::string::npos : end - start));
      if (end == std::string::npos) break;
      start = end + 1;
    }
  }
  const std::string exe = executable_dir();
  if (exe.empty()) return;
  // Installed layout first (<prefix>/bin -> <prefix>/lib/slvnav/plugins), then the build tree (bin/ -> plugins/).
  const fs::path installed = fs::path(exe).parent_path() / SLVNAV_INSTALL_PLUGIN_SUBDIR;
  const fs::path build = fs::path(exe).parent_path() / "plugins";
  if (fs::is_directory(installed)) add_search_path(installed.string());
  else if (fs::is_directory(build)) add_search_path(build.string());
}

void PluginRegistry::load() { load_search_paths(nullptr); }

void PluginRegistry::load_for(const std::set<std::string>& wanted) { load_search_paths(&wanted); }

void PluginRegistry::load_search_paths(const std::set<std::string>* wanted) {
  std::set<std::string>& seen = loaded_files_;  // loading twice is harmless: each file is read once
  for (const auto& sp : search_paths_) {
    boost::system::error_code ec;
    const fs::path p(sp);
    if (fs::is_regular_file(p, ec)) {
      const std::string canon = fs::canonical(p, ec).string();
      if (seen.insert(canon).second) load_cataloged(canon);
      continue;
    }
    if (!fs::is_directory(p, ec)) {
      errors_.push_back(sp + ": plugin path does not exist (fix: correct plugin_paths or SLVNAV_PLUGIN_PATH)");
      continue;
    }
    const std::vector<std::string> files = plugin_files(p.string());
    if (wanted != nullptr) {
      if (const std::optional<std::vector<IndexedLibrary>> index = read_current_index(p.string(), files)) {
        for (const IndexedLibrary& lib : *index) {
          const std::string canon = fs::canonical(p / lib.file, ec).string();
          if (!seen.insert(canon).second) continue;
          const bool used = std::any_of(lib.types.begin(), lib.types.end(),
                                        [&](const auto& t) { return wanted->count(t.second) > 0; });
          if (used) load_cataloged(canon);
          else add_unloaded(canon, lib);
        }
        continue;
      }
    }
    for (const auto& f : files) {
      const std::string canon = fs::canonical(f, ec).string();
      if (seen.insert(canon).second) load_cataloged(canon);
    }
  }
  check_unloaded_duplicates();
}

void PluginRegistry::load_cataloged(const std::string& path) {
  const std::size_t before = libraries_.size();
  load_file(path);
  if (libraries_.size() > before) {
    const PluginLibrary& lib = *libraries_.back();
    known_.push_back(KnownLibrary{lib.path, lib.name, lib.version, true});
  }
}

void PluginRegistry::add_unloaded(const std::string& path, const IndexedLibrary& lib) {
  known_.push_back(KnownLibrary{path, lib.name, lib.version, false});
  for (const auto& t : lib.types) unloaded_types_.push_back(UnloadedType{t.second, t.first, path});
}

void PluginRegistry::check_unloaded_duplicates() {
  // load_file() refuses a type offered twice among loaded libraries; an indexed library that was not loaded must
  // not hide the same conflict (whichever way round the two were found).
  std::set<std::string> names;
  for (const auto& t : types_) names.insert(t.type_name);
  for (const auto& t : unloaded_types_) {
    if (names.insert(t.type_name).second) continue;
    std::string other;
    if (const PluginType* loaded = find(t.type_name)) other = loaded->library->path;
    for (const auto& u : unloaded_types_)
      if (other.empty() && u.type_name == t.type_name && u.library_path != t.library_path) other = u.library_path;
    errors_.push_back(t.library_path + ": type '" + t.type_name + "' is already registered by " + other +
                      "; fix: remove one of the two libraries from the plugin path, or rename the type");
  }
}

void PluginRegistry::load_file(const std::string& path) {
  // dlopen() runs the library's static initialisers and the manifest functions are its code: a crash or hang in
  // either is reported by the supervisor as this library's, "while loading".
  const int identity = register_plugin_identity("", "", path);
  const PluginCallScope loading(identity, "", "load");
  // dlclose(), when the last holder lets go, runs the library's static destructors: its code too.
  std::shared_ptr<boost::dll::shared_library> lib(new boost::dll::shared_library, [identity](boost::dll::shared_library* l) {
    const PluginCallScope unloading(identity, "", "unload");
    delete l;
  });
  try {
    lib->load(path, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    errors_.push_back(path + ": cannot be loaded as a shared library: " + e.what());
    return;
  }
  if (!lib->has("slvnav_plugin_abi") || !lib->has("slvnav_plugin_manifest")) {
    errors_.push_back(path + ": not a slvnav plugin (it exports no slvnav_plugin_abi/slvnav_plugin_manifest; "
                             "fix: register its types with SLVNAV_PLUGIN_LIBRARY, or remove it from the plugin path)");
    return;
  }
  const abi::AbiInfo info = lib->get<abi::AbiInfo()>("slvnav_plugin_abi")();
  if (info.abi_version != SLVNAV_ABI_VERSION || info.manifest_size != sizeof(abi::Manifest)) {
    errors_.push_back(path + ": built against slvnav SDK ABI " + std::to_string(info.abi_version) + " (manifest size " +
                      std::to_string(info.manifest_size) + "), this engine uses ABI " +
                      std::to_string(SLVNAV_ABI_VERSION) + " (manifest size " + std::to_string(sizeof(abi::Manifest)) +
                      "); fix: rebuild the plugin against this engine's SDK");
    return;
  }
  const abi::Manifest* m = lib->get<const abi::Manifest*()>("slvnav_plugin_manifest")();
  if (m == nullptr) {
    errors_.push_back(path + ": slvnav_plugin_manifest() returned no manifest; fix: register the library's types "
                             "with SLVNAV_PLUGIN_LIBRARY");
    return;
  }
  if (const std::string why = struct_size_mismatches(*m); !why.empty()) {
    errors_.push_back(path + ": built against an SDK whose struct layouts differ from this engine's (" + why +
                      "); fix: rebuild the plugin against this engine's SDK with the same compiler flags");
    return;
  }
  if (m->fingerprint == nullptr || std::strcmp(m->fingerprint, SLVNAV_BUILD_FINGERPRINT) != 0) {
    errors_.push_back(path + ": build fingerprint '" + std::string(m->fingerprint ? m->fingerprint : "(none)") +
                      "' differs from the engine's '" SLVNAV_BUILD_FINGERPRINT
                      "'; fix: rebuild the plugin with the same compiler family, standard library and Eigen");
    return;
  }
  auto library = std::make_shared<PluginLibrary>();
  library->path = path;
  library->name = m->library_name ? m->library_name : "";
  library->version = m->library_version ? m->library_version : "";
  library->handle = lib;
  library->manifest = m;
  std::vector<PluginType> offered;
  for (std::uint32_t i = 0; i < m->entry_count; ++i) {
    const abi::Entry& e = m->entries[i];
    const int role = static_cast<int>(e.role);
    if (e.type_name == nullptr || *e.type_name == '\0' || e.create == nullptr || e.destroy == nullptr || role < 0 ||
        role > static_cast<int>(Role::kMeasurementModel) || (e.param_count > 0 && e.params == nullptr) ||
        (e.input_count > 0 && e.inputs == nullptr) || (e.output_count > 0 && e.outputs == nullptr)) {
      errors_.push_back(path + ": manifest entry " + std::to_string(i) + " is malformed (name, role, create/destroy, "
                                                                         "params or ports missing)");
      return;
    }
    // Every name is read as a C string later (YAML keys, ports, messages): a null one would end the engine there,
    // far from the library that declared it.
    if (const std::string why = unnamed_declaration(e); !why.empty()) {
      errors_.push_back(path + ": type '" + e.type_name + "' declares " + why +
                        "; fix: give every parameter and port a name in the plugin's declarations");
      return;
    }
    if (e.role == Role::kMeasurementModel && e.input_count != 1) {
      errors_.push_back(path + ": measurement model '" + e.type_name + "' must declare exactly one input port");
      return;
    }
    offered.push_back(PluginType{e.type_name, e.role, e.summary ? e.summary : "", &e, library, -1});
  }
  for (std::size_t i = 0; i < offered.size(); ++i) {
    const PluginType& t = offered[i];
    for (std::size_t j = 0; j < i; ++j) {
      if (t.type_name != offered[j].type_name) continue;
      errors_.push_back(path + ": type '" + t.type_name + "' is registered twice by this library (manifest entries " +
                        std::to_string(j) + " and " + std::to_string(i) +
                        "); fix: remove one of them from SLVNAV_PLUGIN_LIBRARY, or rename it");
      return;
    }
    if (const PluginType* other = find(t.type_name)) {
      errors_.push_back(path + ": type '" + t.type_name + "' is already registered by " + other->library->path +
                        "; fix: remove one of the two libraries from the plugin path, or rename the type");
      return;
    }
  }
  libraries_.push_back(library);
  for (auto& t : offered) {
    t.identity = register_plugin_identity(t.type_name, library->name, path);
    types_.push_back(std::move(t));
  }
}

void PluginRegistry::throw_if_errors() const {
  if (errors_.empty()) return;
  std::string msg;
  for (const auto& e : errors_) msg += "plugin error: " + e + "\n";
  throw PluginLoadError(msg);
}

const PluginType* PluginRegistry::find(const std::string& type_name) const {
  for (const auto& t : types_)
    if (t.type_name == type_name) return &t;
  return nullptr;
}

std::vector<const PluginType*> PluginRegistry::types() const {
  std::vector<const PluginType*> out;
  for (const auto& t : types_) out.push_back(&t);
  std::sort(out.begin(), out.end(), [](const PluginType* a, const PluginType* b) {
    return a->role != b->role ? a->role < b->role : a->type_name < b->type_name;
  });
  return out;
}

std::vector<std::string> PluginRegistry::type_names(Role role) const {
  std::vector<std::string> out;
  for (const auto& t : types_)
    if (t.role == role) out.push_back(t.type_name);
  for (const auto& t : unloaded_types_)
    if (t.role == role) out.push_back(t.type_name);
  std::sort(out.begin(), out.end());
  return out;
}

std::shared_ptr<Plugin> PluginRegistry::create(const PluginType& type, const std::string& node) const {
  Plugin* raw = nullptr;
  try {
    const PluginCallScope scope(type.identity, node, "create (its constructor)");
    raw = type.entry->create();
  } catch (const std::exception& e) {
    throw RuntimeError(node + ": the constructor of '" + type.type_name + "' (" + type.library->path + ") threw: " + e.what());
  } catch (...) {
    throw RuntimeError(node + ": the constructor of '" + type.type_name + "' (" + type.library->path + ") threw");
  }
  if (raw == nullptr) throw RuntimeError(node + ": '" + type.type_name + "' create() returned null");
  auto library = type.library;  // keeps the code of destroy() and of the object's vtable loaded
  auto destroy = type.entry->destroy;
  return std::shared_ptr<Plugin>(raw, [library, destroy, identity = type.identity, node](Plugin* p) {
    const PluginCallScope scope(identity, node, "destroy (its destructor)");
    destroy(p);
  });
}

// The plugin index (plugin_registry.hpp): one line per field, tab-separated, so that names with spaces survive.
//   slvnav-plugin-index <TAB> 1
//   engine  <TAB> <SDK ABI version> <TAB> <build fingerprint>
//   library <TAB> <file name> <TAB> <size, bytes> <TAB> <modification time, ns> <TAB> <name> <TAB> <version>
//   type    <TAB> <role number> <TAB> <type name>          (the types of the library line above)

namespace {

constexpr const char* kIndexMagic = "slvnav-plugin-index";
constexpr int kIndexVersion = 1;

/// Size and modification time (ns) of a file: what tells an index entry from a rebuilt library.
bool file_stamp(const std::string& path, std::int64_t& size, std::int64_t& mtime_ns) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return false;
  size = static_cast<std::int64_t>(st.st_size);
  mtime_ns = static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + static_cast<std::int64_t>(st.st_mtim.tv_nsec);
  return true;
}

std::vector<std::string> split_tabs(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = line.find('\t', start);
    out.push_back(line.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) return out;
    start = end + 1;
  }
}

std::string engine_line() {
  return std::string("engine\t") + std::to_string(SLVNAV_ABI_VERSION) + "\t" + SLVNAV_BUILD_FINGERPRINT;
}

}  // namespace

std::vector<std::string> PluginRegistry::plugin_files(const std::string& folder) {
  std::vector<std::string> files;
  boost::system::error_code ec;
  for (fs::directory_iterator it(fs::path(folder), ec), end; !ec && it != end; it.increment(ec)) {
    if (fs::is_regular_file(it->path()) && it->path().extension() == ".so") files.push_back(it->path().string());
  }
  std::sort(files.begin(), files.end());  // deterministic order, so duplicate reports are stable
  return files;
}

std::optional<std::vector<PluginRegistry::IndexedLibrary>> PluginRegistry::read_current_index(
    const std::string& folder, const std::vector<std::string>& files) {
  std::ifstream in((fs::path(folder) / kPluginIndexFile).string());
  if (!in) return std::nullopt;
  std::string line;
  if (!std::getline(in, line) || line != std::string(kIndexMagic) + "\t" + std::to_string(kIndexVersion))
    return std::nullopt;
  // Written by another engine build: its libraries may not even load here.
  if (!std::getline(in, line) || line != engine_line()) return std::nullopt;
  std::vector<IndexedLibrary> libs;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split_tabs(line);
    if (f.size() == 6 && f[0] == "library") {
      IndexedLibrary lib;
      lib.file = f[1];
      lib.name = f[4];
      lib.version = f[5];
      try {
        lib.size = std::stoll(f[2]);
        lib.mtime_ns = std::stoll(f[3]);
      } catch (const std::exception&) {
        return std::nullopt;
      }
      libs.push_back(std::move(lib));
    } else if (f.size() == 3 && f[0] == "type" && !libs.empty()) {
      int role = -1;
      try {
        role = std::stoi(f[1]);
      } catch (const std::exception&) {
        return std::nullopt;
      }
      if (role < 0 || role > static_cast<int>(Role::kMeasurementModel) || f[2].empty()) return std::nullopt;
      libs.back().types.emplace_back(static_cast<Role>(role), f[2]);
    } else {
      return std::nullopt;  // not written by write_plugin_index(): do not trust any of it
    }
  }
  // Current only when it names exactly the libraries of the folder, each unchanged since it was written: a new,
  // removed, rebuilt or replaced library makes the whole folder load as if there were no index.
  if (libs.size() != files.size()) return std::nullopt;
  for (std::size_t i = 0; i < libs.size(); ++i) {
    std::int64_t size = 0, mtime_ns = 0;
    if (fs::path(files[i]).filename().string() != libs[i].file || !file_stamp(files[i], size, mtime_ns) ||
        size != libs[i].size || mtime_ns != libs[i].mtime_ns)
      return std::nullopt;
  }
  return libs;
}

void write_plugin_index(const std::string& folder) {
  if (!fs::is_directory(fs::path(folder))) throw RuntimeError("plugin index: '" + folder + "' is not a folder");
  PluginRegistry reg;
  reg.add_search_path(folder);
  reg.load();
  reg.throw_if_errors();  // an index lists only libraries that load; a broken one must be fixed or removed first
  std::ostringstream os;
  os << kIndexMagic << '\t' << kIndexVersion << '\n' << engine_line() << '\n';
  for (const auto& lib : reg.libraries()) {
    std::int64_t size = 0, mtime_ns = 0;
    if (!file_stamp(lib->path, size, mtime_ns)) throw RuntimeError("plugin index: cannot stat '" + lib->path + "'");
    os << "library\t" << fs::path(lib->path).filename().string() << '\t' << size << '\t' << mtime_ns << '\t'
       << lib->name << '\t' << lib->version << '\n';
    for (const PluginType* t : reg.types())
      if (t->library == lib) os << "type\t" << static_cast<int>(t->role) << '\t' << t->type_name << '\n';
  }
  // Written beside and renamed over the old one: a concurrent reader sees the old index or the new, never half.
  const fs::path target = fs::path(folder) / kPluginIndexFile;
  const fs::path tmp = fs::path(folder) / (std::string(kPluginIndexFile) + ".tmp-" + std::to_string(::getpid()));
  {
    std::ofstream out(tmp.string(), std::ios::binary | std::ios::trunc);
    out << os.str();
    out.close();
    if (!out) throw RuntimeError("plugin index: cannot write '" + tmp.string() + "'");
  }
  boost::system::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw RuntimeError("plugin index: cannot write '" + target.string() + "'");
  }
}

}  // namespace slvnav::engine
