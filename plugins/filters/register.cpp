// The slvnav_filters module: three filter types sharing one error-state filter (see README.md).
#include <slvnav_filters/filter_plugins.hpp>

#include <slvnav/register.hpp>

using slvnav::filters::AdaptiveSageHusaFilterPlugin;
using slvnav::filters::KalmanFilterPlugin;
using slvnav::filters::SageHusaFilterPlugin;

SLVNAV_PLUGIN_LIBRARY(
    "slvnav_filters", "1.0.0",
    slvnav::make_entry<KalmanFilterPlugin>("kalman_filter",
                                           "18-state error-state KF, fixed U = r_scale * R, chi-square gate, Joseph form")
        .with_params(slvnav::filters::kKalmanFilterParams),
    slvnav::make_entry<SageHusaFilterPlugin>("sage_husa_filter",
                                             "the KF with the eq 44 Sage-Husa noise estimator, one forgetting factor")
        .with_params(slvnav::filters::kSageHusaFilterParams),
    slvnav::make_entry<AdaptiveSageHusaFilterPlugin>(
        "adaptive_sage_husa_filter", "the KF with the eq 44 estimator and a forgetting-factor matrix diag(beta_1..6)")
        .with_params(slvnav::filters::kAdaptiveSageHusaFilterParams))
