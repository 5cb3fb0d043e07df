// The slvnav_slv_models module: measurement models for the structured-light (SLV) channel (see README.md).
#include <slvnav_slv_models/relative_pose_paper.hpp>

#include <slvnav/register.hpp>

SLVNAV_PLUGIN_LIBRARY(
    "slvnav_slv_models", "1.0.0",
    slvnav::make_entry<slvnav::slv_models::RelativePosePaperModel>(
        "relative_pose_paper",
        "the paper's relative rotation/translation residual (eqs 34-41, math.md 5.2-5.3), treated as absolute")
        .with_params(slvnav::slv_models::kRelativePosePaperParams)
        .with_inputs(slvnav::slv_models::kRelativePosePaperInputs))
