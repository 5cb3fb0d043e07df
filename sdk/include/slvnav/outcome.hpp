// slvnav SDK: why an aiding epoch did or did not update the filter, as a code.
//
// A MeasurementModel returns an Outcome from linearize() (kOk: it formed a measurement); a Filter sets
// UpdateResult::outcome in update() (kOk: accepted); the engine adds its own (invalid_linearization, clone_only).
// Code that reacts to an outcome compares codes, never text. outcome_name() is the stable text the outputs carry:
// updates.csv's `reason` column and summary.json's counters `epochs_not_formed_<name>` / `epochs_rejected_<name>`;
// a name, once published, never changes meaning. A plugin author with a reason not listed uses the nearest code
// (kNotFormed at worst) and counts the detail through the Reporter.
#pragma once

#include <cstdint>

namespace slvnav {

enum class Outcome : std::uint8_t {
  kOk = 0,  ///< "": formed (model) / accepted (filter)

  // A model formed no measurement.
  kNotFormed,           ///< "not_formed": no more specific code applies
  kWrongSample,         ///< "wrong_sample": a sample kind or size the model does not take
  kNoPixels,            ///< "no_pixels": the frame carries no usable image features
  kTooFewNodes,         ///< "too_few_nodes": fewer features than the fit needs
  kTooFar,              ///< "too_far": outside the model's working range
  kNoRelative,          ///< "no_relative": a relative model's sample carries no relative motion
  kNoPreviousEpoch,     ///< "no_previous_epoch": the relative motion's first epoch is not the one remembered
  kTrackChanged,        ///< "track_changed": the image track changed between the two epochs
  kPredictionFailed,    ///< "prediction_failed": the features cannot be predicted from the nominal state
  kFitFailed,           ///< "fit_failed": the model's own pose fit did not converge
  kNoAssociation,       ///< "no_association": the data association has not decided yet
  kAssociationLost,     ///< "association_lost": the data association was declared lost
  kAssociationMisfit,   ///< "association_misfit": the associated features do not fit (wrong labels)
  kHeadingUncertain,    ///< "heading_uncertain": the prior heading is too uncertain to label the features
  kDirectionAmbiguous,  ///< "direction_ambiguous": a line's direction cannot be told from the frame

  // The model's or the filter's innovation gate refused it.
  kGate,  ///< "gate"

  // A filter refused the measurement.
  kNotPositiveDefinite,  ///< "not_positive_definite": the innovation covariance S is not positive definite
  kNonFinite,            ///< "non_finite": z, H or R holds a NaN or infinity
  kNoClone,              ///< "no_clone": a relative measurement without the clone it refers to
  kEmpty,                ///< "empty": dim = 0 without a clone request
  kBadSource,            ///< "bad_source": Linearization::source outside the method's aiding entries
  kBadDimension,         ///< "bad_dimension": dim outside 1..kMaxMeasDim
  kRejected,             ///< "rejected": refused without a more specific code

  // The engine's own.
  kInvalidLinearization,  ///< "invalid_linearization": the model formed a measurement the engine cannot use
  kCloneOnly,             ///< "clone_only": a clone request only (dim = 0): neither accepted nor rejected
};

/// The stable text of an outcome (static storage); "" for kOk.
constexpr const char* outcome_name(Outcome o) {
  switch (o) {
    case Outcome::kOk: return "";
    case Outcome::kNotFormed: return "not_formed";
    case Outcome::kWrongSample: return "wrong_sample";
    case Outcome::kNoPixels: return "no_pixels";
    case Outcome::kTooFewNodes: return "too_few_nodes";
    case Outcome::kTooFar: return "too_far";
    case Outcome::kNoRelative: return "no_relative";
    case Outcome::kNoPreviousEpoch: return "no_previous_epoch";
    case Outcome::kTrackChanged: return "track_changed";
    case Outcome::kPredictionFailed: return "prediction_failed";
    case Outcome::kFitFailed: return "fit_failed";
    case Outcome::kNoAssociation: return "no_association";
    case Outcome::kAssociationLost: return "association_lost";
    case Outcome::kAssociationMisfit: return "association_misfit";
    case Outcome::kHeadingUncertain: return "heading_uncertain";
    case Outcome::kDirectionAmbiguous: return "direction_ambiguous";
    case Outcome::kGate: return "gate";
    case Outcome::kNotPositiveDefinite: return "not_positive_definite";
    case Outcome::kNonFinite: return "non_finite";
    case Outcome::kNoClone: return "no_clone";
    case Outcome::kEmpty: return "empty";
    case Outcome::kBadSource: return "bad_source";
    case Outcome::kBadDimension: return "bad_dimension";
    case Outcome::kRejected: return "rejected";
    case Outcome::kInvalidLinearization: return "invalid_linearization";
    case Outcome::kCloneOnly: return "clone_only";
  }
  return "unknown";
}

}  // namespace slvnav
