// The slvnav_pose_aiding module: motion capture as an aiding source (see README.md).
#include <slvnav_pose_aiding/absolute_pose.hpp>
#include <slvnav_pose_aiding/pose_degrader.hpp>
#include <slvnav_pose_aiding/pose_gyro_bridge.hpp>

#include <slvnav/register.hpp>

SLVNAV_PLUGIN_LIBRARY(
    "slvnav_pose_aiding", "1.0.0",
    slvnav::make_entry<slvnav::pose_aiding::PoseDegrader>(
        "pose_degrader",
        "a pose stream as a motion-capture link delivers it: decimation or rate, noise, dropouts, latency")
        .with_params(slvnav::pose_aiding::kPoseDegraderParams)
        .with_inputs(slvnav::pose_aiding::kPoseDegraderInputs)
        .with_outputs(slvnav::pose_aiding::kPoseDegraderOutputs),
    slvnav::make_entry<slvnav::pose_aiding::AbsolutePoseModel>(
        "absolute_pose", "an absolute pose fix (attitude and position, world frame) with R from its configured noise")
        .with_params(slvnav::pose_aiding::kAbsolutePoseParams)
        .with_inputs(slvnav::pose_aiding::kAbsolutePoseInputs),
    slvnav::make_entry<slvnav::pose_aiding::PoseGyroBridge>(
        "pose_gyro_bridge",
        "poses of a measured pose stream at other times, the attitude bridged by the real gyro (never interpolated)")
        .with_params(slvnav::pose_aiding::kPoseGyroBridgeParams)
        .with_inputs(slvnav::pose_aiding::kPoseGyroBridgeInputs)
        .with_outputs(slvnav::pose_aiding::kPoseGyroBridgeOutputs))
