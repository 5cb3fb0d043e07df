// The slvnav_slv_models module: measurement models for the structured-light (SLV) channel (see README.md).
#include <slvnav_slv_models/floor_features_pose.hpp>
#include <slvnav_slv_models/floor_pattern_pose.hpp>
#include <slvnav_slv_models/relative_pose_clone.hpp>
#include <slvnav_slv_models/relative_pose_paper.hpp>

#include <slvnav/register.hpp>

SLVNAV_PLUGIN_LIBRARY(
    "slvnav_slv_models", "1.1.0",
    slvnav::make_entry<slvnav::slv_models::RelativePosePaperModel>(
        "relative_pose_paper",
        "the paper's relative rotation/translation residual (eqs 34-41, docs/math.md §5.2-5.3), treated as absolute")
        .with_params(slvnav::slv_models::kRelativePosePaperParams)
        .with_inputs(slvnav::slv_models::kRelativePosePaperInputs),
    slvnav::make_entry<slvnav::slv_models::RelativePoseCloneModel>(
        "relative_pose_clone",
        "relative SLV motion with stochastic cloning in disjoint frame pairs, sensor-derived R (docs/math.md §5.4 a)")
        .with_params(slvnav::slv_models::kRelativePoseCloneParams.items)
        .with_inputs(slvnav::slv_models::kRelativePoseCloneInputs),
    slvnav::make_entry<slvnav::slv_models::FloorPatternPoseModel>(
        "floor_pattern_pose",
        "absolute attitude and position on the known floor pattern, INS-resolved association (docs/math.md §5.4 b)")
        .with_params(slvnav::slv_models::kFloorPatternPoseParams.items)
        .with_inputs(slvnav::slv_models::kFloorPatternPoseInputs),
    slvnav::make_entry<slvnav::slv_models::FloorFeaturesPoseModel>(
        "floor_features_pose",
        "absolute pose from every floor-grid feature in view (nodes, laser/grid crossings, centre), pixel-space fit, "
        "INS-resolved association (ours, beyond the paper)")
        .with_params(slvnav::slv_models::kFloorFeaturesPoseParams.items)
        .with_inputs(slvnav::slv_models::kFloorFeaturesPoseInputs))
