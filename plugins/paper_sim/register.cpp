// The slvnav_paper_sim plugin library: the paper's simulated flight and its IMU (docs/math.md §3, §4).
#include <slvnav/register.hpp>
#include <slvnav_paper_sim/imu_simulator.hpp>
#include <slvnav_paper_sim/paper_trajectory.hpp>

using slvnav::paper_sim::ImuSimulator;
using slvnav::paper_sim::PaperTrajectory;

SLVNAV_PLUGIN_LIBRARY("slvnav_paper_sim", "1.0.0",
                      slvnav::make_entry<PaperTrajectory>(
                          "paper_trajectory",
                          "the paper's 300 s multirotor flight (truth pose, velocity, angular rate, specific force)")
                          .with_params(PaperTrajectory::kParams)
                          .with_outputs(PaperTrajectory::kOutputs),
                      slvnav::make_entry<ImuSimulator>(
                          "imu_simulator",
                          "IMU errors of the paper: gyro constant + Markov bias + ARW, accel Markov bias (+ white)")
                          .with_params(ImuSimulator::kParams)
                          .with_inputs(ImuSimulator::kInputs)
                          .with_outputs(ImuSimulator::kOutputs))
