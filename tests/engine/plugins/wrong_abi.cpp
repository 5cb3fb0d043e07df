// A library that claims another SDK ABI version: the engine must refuse it before reading its manifest.
#include <slvnav/register.hpp>

extern "C" SLVNAV_EXPORT slvnav::abi::AbiInfo slvnav_plugin_abi() { return slvnav::abi::AbiInfo{999, 8}; }
extern "C" SLVNAV_EXPORT const slvnav::abi::Manifest* slvnav_plugin_manifest() { return nullptr; }
