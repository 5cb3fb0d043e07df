// slvnav SDK umbrella header: include this in a plugin library.
#pragma once

#include <slvnav/earth_model.hpp>
#include <slvnav/nav_math.hpp>
#include <slvnav/nav_state.hpp>
#include <slvnav/outcome.hpp>
#include <slvnav/params.hpp>
#include <slvnav/plugin.hpp>
#include <slvnav/random.hpp>
#include <slvnav/register.hpp>
#include <slvnav/samples.hpp>
#include <slvnav/status.hpp>
#include <slvnav/time_windows.hpp>
