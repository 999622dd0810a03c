// Policy iteration on a rank's part of the quotient system (src/mpi/policy_iteration.cpp).
#pragma once
#include "apsolve/mpi/distributed.hpp"
#include "properties/detail.hpp"

namespace apsolve::mpi {

// The serial policy_iteration (src/properties/policy_iteration.cpp) over the ranks, collective:
// `sys` is this rank's part (its classes, the shared end components, the inputs that `halo`
// fills), each policy's values solved by the engine's KSP (DistributedOperators::krylov, Jacobi
// on the right), certified by the serial certify_enclosure with the halo's sweep. False, on
// every rank, where it does not certify (no proper policy, a solve that fails, a check that
// fails, LRA's stay rows, the stop flag): the caller's interval iteration runs instead.
bool distributed_policy_iteration(const DistributedOperators& ops, const property_detail::System& sys,
                                  const property_detail::SweepHalo& halo, bool maximise, double floor,
                                  const Limits& limits, property_detail::Iteration& it);

}  // namespace apsolve::mpi
