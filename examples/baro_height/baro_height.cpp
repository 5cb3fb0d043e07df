// The example plugin library: registers the two types of baro_height.hpp.
#include "baro_height.hpp"

SLVNAV_PLUGIN_LIBRARY("slvnav_baro_height", "1.0.0",
                      slvnav::make_entry<baro::BaroHeight>("baro_height",
                                                           "barometric height simulated from a pose channel")
                          .with_params(baro::kBaroParams).with_inputs(baro::kBaroIn).with_outputs(baro::kBaroOut),
                      slvnav::make_entry<baro::BaroHeightModel>("baro_height_model", "height measurement model (dP_z)")
                          .with_params(baro::kModelParams).with_inputs(baro::kModelIn))
