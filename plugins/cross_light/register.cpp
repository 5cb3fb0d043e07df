// The slvnav_cross_light plugin library: its one manifest.
#include <slvnav/register.hpp>
#include <slvnav_cross_light/nodes.hpp>

using slvnav::make_entry;
using namespace slvnav::cross_light;

SLVNAV_PLUGIN_LIBRARY(
    "slvnav_cross_light", "1.0.0",
    make_entry<CrossLightSimulatorNode>("cross_light_simulator",
                                        "cross-structured-light sensor over a floor pattern: truth -> pixels")
        .with_params(kSimulatorParams.items)
        .with_inputs(kSimulatorInputs)
        .with_outputs(kSimulatorOutputs),
    make_entry<CrossLightSolverNode>("cross_light_solver",
                                     "cross-light pixels -> segment-frame pose, height, relative motion (eqs 1-19)")
        .with_params(kSolverParams.items)
        .with_inputs(kSolverInputs)
        .with_outputs(kSolverOutputs),
    make_entry<SlvChainNode>("slv_chain", "the paper's SLV-only method: chain the SLV relative motion")
        .with_params(kChainParams)
        .with_inputs(kChainInputs)
        .with_outputs(kChainOutputs))
