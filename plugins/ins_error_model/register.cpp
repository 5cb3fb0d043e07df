// Plugin module `slvnav_ins`: registers the `ins_error_model` propagator (logic in slvnav_ins_core).
#include <slvnav/register.hpp>
#include <slvnav_ins/ins_propagator.hpp>
#include <slvnav_ins/params.hpp>

SLVNAV_PLUGIN_LIBRARY("slvnav_ins", "0.1.0",
                      slvnav::make_entry<slvnav::ins::InsErrorModel>(
                          "ins_error_model",
                          "strapdown INS in Earth-fixed ENU with the paper's 18-state error model (eqs 20-30)")
                          .with_params(slvnav::ins::kInsErrorModelParams))
