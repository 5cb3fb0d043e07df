// The slvnav_fault_injection module: sensor faults as configuration (see README.md).
#include <slvnav_fault_injection/fault_injector.hpp>

#include <slvnav/register.hpp>

SLVNAV_PLUGIN_LIBRARY(
    "slvnav_fault_injection", "1.0.0",
    slvnav::make_entry<slvnav::fault_injection::ImuFaults>(
        "imu_faults", "IMU faults: gaps, stuck values, NaN samples, clock jumps, latency spikes, each counted")
        .with_params(slvnav::fault_injection::kImuFaultsParams)
        .with_inputs(slvnav::fault_injection::kImuFaultsInputs)
        .with_outputs(slvnav::fault_injection::kImuFaultsOutputs),
    slvnav::make_entry<slvnav::fault_injection::SlvFaults>(
        "slv_faults",
        "structured-light faults on the pixels: dropouts, wrong-association bursts, stuck frames, NaN, clock jumps, "
        "latency spikes, each counted")
        .with_params(slvnav::fault_injection::kSlvFaultsParams)
        .with_inputs(slvnav::fault_injection::kSlvFaultsInputs)
        .with_outputs(slvnav::fault_injection::kSlvFaultsOutputs))
