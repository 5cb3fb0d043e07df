// slvnav SDK: how a plugin library declares what it offers.
//
// Exactly one .cpp of a plugin library writes
//
//   SLVNAV_PLUGIN_LIBRARY("my_library", "1.0.0",
//       slvnav::make_entry<MySource>("my_source", "one-line summary")
//           .with_params(kMySourceParams).with_inputs(kMySourceInputs).with_outputs(kMySourceOutputs),
//       slvnav::make_entry<MyFilter>("my_filter", "one-line summary").with_params(kMyFilterParams))
//
// which exports two extern "C" functions (and nothing else: slvnav_add_plugin() builds with hidden visibility and
// an export list, sdk/cmake/SlvnavPlugin.cmake):
//   slvnav_plugin_abi()      -> {SDK ABI version, sizeof(Manifest)}: plain integers, read first, so that a library
//                               built against another SDK is refused before any struct of it is trusted. This
//                               function and AbiInfo never change, so that any engine can read any library's values;
//   slvnav_plugin_manifest() -> the Manifest: first the struct-size table (sizeof, in bytes, of every struct that
//                               crosses the boundary, in the order of SLVNAV_ABI_STRUCTS), then the build
//                               fingerprint (compiler ABI, Eigen version and alignment), library name and version,
//                               and the entries.
// The engine (engine/src/plugin_registry.cpp, at load) checks them in that order against its own values: the
// version and the Manifest's size, then every size of the table, then the fingerprint, and only then reads the
// entries; it refuses a mismatch with a message naming the file, the struct and both values. The size table catches
// what the version number cannot: a library built against an edited SDK whose version was not bumped, or with
// flags that change a layout (e.g. -D_GLIBCXX_DEBUG, which changes std::vector and std::map).
// Instances are created and destroyed by the entry's functions, i.e. inside the library that owns their code.
#pragma once

#include <slvnav/plugin.hpp>

#include <cstdint>
#include <type_traits>

#if defined(_WIN32)
#define SLVNAV_EXPORT __declspec(dllexport)
#else
#define SLVNAV_EXPORT __attribute__((visibility("default")))
#endif

/// Bump on any change to a type that crosses the plugin boundary (samples, states, roles, manifest).
#define SLVNAV_ABI_VERSION 6

/// Every struct that crosses the plugin boundary, by value, pointer or reference (X(name, type)), in the order of
/// the Manifest's size table. Append only; a change of this list is a change of the ABI (bump the version).
/// Polymorphic interfaces (Plugin and the roles, Reporter, Emitter) are not listed: they cross as pointers to
/// vtables, whose layout the ABI version covers; Eigen types are covered by the build fingerprint.
#define SLVNAV_ABI_STRUCTS(X)                                \
  X("Manifest", ::slvnav::abi::Manifest)                     \
  X("Entry", ::slvnav::abi::Entry)                           \
  X("ParamSpec", ::slvnav::ParamSpec)                        \
  X("PortDecl", ::slvnav::PortDecl)                          \
  X("Params", ::slvnav::Params)                              \
  X("Status", ::slvnav::Status)                              \
  X("RunContext", ::slvnav::RunContext)                      \
  X("ImuSample", ::slvnav::ImuSample)                        \
  X("PoseSample", ::slvnav::PoseSample)                      \
  X("CrossLightObservation", ::slvnav::CrossLightObservation) \
  X("FeatureTruth", ::slvnav::FeatureTruth)                  \
  X("FloorFeatures", ::slvnav::FloorFeatures)                \
  X("SlvMeasurement", ::slvnav::SlvMeasurement)              \
  X("VectorMeasurement", ::slvnav::VectorMeasurement)        \
  X("GrayImage", ::slvnav::GrayImage)                        \
  X("Sample", ::slvnav::Sample)                              \
  X("NavState", ::slvnav::NavState)                          \
  X("ErrorTransition", ::slvnav::ErrorTransition)            \
  X("Linearization", ::slvnav::Linearization)                \
  X("UpdateResult", ::slvnav::UpdateResult)

#define SLVNAV_STR2(x) #x
#define SLVNAV_STR(x) SLVNAV_STR2(x)

#if defined(__GLIBCXX__)
#define SLVNAV_STDLIB_ID "libstdc++ cxx11abi=" SLVNAV_STR(_GLIBCXX_USE_CXX11_ABI)
#elif defined(_LIBCPP_VERSION)
#define SLVNAV_STDLIB_ID "libc++ " SLVNAV_STR(_LIBCPP_VERSION)
#else
#define SLVNAV_STDLIB_ID "unknown-stdlib"
#endif

#if defined(__clang__)
#define SLVNAV_COMPILER_ID "clang-itanium"
#elif defined(__GNUC__)
#define SLVNAV_COMPILER_ID "gcc-itanium"
#else
#define SLVNAV_COMPILER_ID "unknown-compiler"
#endif

#if defined(EIGEN_DONT_VECTORIZE)
#define SLVNAV_EIGEN_VEC "novec"
#else
#define SLVNAV_EIGEN_VEC "vec"
#endif

/// Everything that must agree between the engine and a plugin for Eigen members and std types to have one
/// layout. Clang and GCC share the Itanium C++ ABI and libstdc++ layout, so both compilers may be mixed.
#define SLVNAV_BUILD_FINGERPRINT                                                                       \
  SLVNAV_COMPILER_ID " " SLVNAV_STDLIB_ID " eigen=" SLVNAV_STR(EIGEN_WORLD_VERSION) "." SLVNAV_STR( \
      EIGEN_MAJOR_VERSION) "." SLVNAV_STR(EIGEN_MINOR_VERSION) " eigen_max_align=" SLVNAV_STR(EIGEN_MAX_STATIC_ALIGN_BYTES) " " SLVNAV_EIGEN_VEC

namespace slvnav::abi {

/// What slvnav_plugin_abi() returns. Never changes layout.
struct AbiInfo {
  std::uint32_t abi_version;
  std::uint32_t manifest_size;
};

/// The struct names of SLVNAV_ABI_STRUCTS, for the engine's messages (index = position in the size table).
#define SLVNAV_ABI_STRUCT_NAME(name, type) name,
inline constexpr const char* kStructNames[] = {SLVNAV_ABI_STRUCTS(SLVNAV_ABI_STRUCT_NAME)};
#undef SLVNAV_ABI_STRUCT_NAME
inline constexpr std::uint32_t kStructCount = static_cast<std::uint32_t>(sizeof(kStructNames) / sizeof(kStructNames[0]));

/// One type a library offers.
struct Entry {
  const char* type_name;  ///< the `type:` used in YAML; unique across all loaded libraries
  Role role;
  const char* summary;    ///< one line for `slvnav plugins`
  const ParamSpec* params;
  std::uint32_t param_count;
  const PortDecl* inputs;   ///< sources: input ports; measurement models: exactly one, the accepted kind
  std::uint32_t input_count;
  const PortDecl* outputs;  ///< sources: output ports
  std::uint32_t output_count;
  Plugin* (*create)();     ///< called by the engine; may throw (caught and reported with the node name)
  void (*destroy)(Plugin*);  ///< called by the engine when the last reference goes

  template <std::size_t N>
  Entry& with_params(const ParamSpec (&p)[N]) {
    params = p;
    param_count = static_cast<std::uint32_t>(N);
    return *this;
  }
  template <std::size_t N>
  Entry& with_inputs(const PortDecl (&p)[N]) {
    inputs = p;
    input_count = static_cast<std::uint32_t>(N);
    return *this;
  }
  template <std::size_t N>
  Entry& with_outputs(const PortDecl (&p)[N]) {
    outputs = p;
    output_count = static_cast<std::uint32_t>(N);
    return *this;
  }
};

struct Manifest {
  std::uint32_t abi_version;
  std::uint32_t manifest_size;
  /// sizeof() of each struct of SLVNAV_ABI_STRUCTS as the library was compiled, in bytes; read by the engine
  /// right after the two values above, before anything else of the library is trusted.
  std::uint32_t struct_size_count;
  const std::uint32_t* struct_sizes;
  const char* fingerprint;
  const char* library_name;
  const char* library_version;
  std::uint32_t entry_count;
  const Entry* entries;
};

template <typename T>
constexpr Role role_of() {
  if constexpr (std::is_base_of_v<MeasurementSource, T>) return Role::kSource;
  else if constexpr (std::is_base_of_v<Propagator, T>) return Role::kPropagator;
  else if constexpr (std::is_base_of_v<Filter, T>) return Role::kFilter;
  else {
    static_assert(std::is_base_of_v<MeasurementModel, T>, "a plugin type derives from one SDK role");
    return Role::kMeasurementModel;
  }
}

}  // namespace slvnav::abi

namespace slvnav {

/// Builds an Entry for plugin class T (default-constructible, derived from one role); add its parameters and
/// ports with with_params(), with_inputs(), with_outputs() (arrays with static storage duration).
template <typename T>
abi::Entry make_entry(const char* type_name, const char* summary) {
  return abi::Entry{type_name, abi::role_of<T>(), summary, nullptr, 0u, nullptr, 0u, nullptr, 0u,
                    []() -> Plugin* { return new T(); }, [](Plugin* p) { delete p; }};
}

}  // namespace slvnav

/// One element of a size table: sizeof(type) in bytes.
#define SLVNAV_ABI_STRUCT_SIZE(name, type) static_cast<std::uint32_t>(sizeof(type)),

#define SLVNAV_PLUGIN_LIBRARY(library_name, library_version, ...)                                        \
  extern "C" SLVNAV_EXPORT ::slvnav::abi::AbiInfo slvnav_plugin_abi() {                                 \
    return ::slvnav::abi::AbiInfo{SLVNAV_ABI_VERSION,                                                   \
                                  static_cast<std::uint32_t>(sizeof(::slvnav::abi::Manifest))};         \
  }                                                                                                     \
  extern "C" SLVNAV_EXPORT const ::slvnav::abi::Manifest* slvnav_plugin_manifest() {                    \
    static const ::slvnav::abi::Entry entries[] = {__VA_ARGS__};                                        \
    static const std::uint32_t struct_sizes[] = {SLVNAV_ABI_STRUCTS(SLVNAV_ABI_STRUCT_SIZE)};           \
    static const ::slvnav::abi::Manifest manifest{SLVNAV_ABI_VERSION,                                   \
                                                  static_cast<std::uint32_t>(sizeof(::slvnav::abi::Manifest)), \
                                                  ::slvnav::abi::kStructCount,                          \
                                                  struct_sizes,                                         \
                                                  SLVNAV_BUILD_FINGERPRINT,                             \
                                                  library_name,                                         \
                                                  library_version,                                      \
                                                  static_cast<std::uint32_t>(sizeof(entries) / sizeof(entries[0])), \
                                                  entries};                                             \
    return &manifest;                                                                                   \
  }
