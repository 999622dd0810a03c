// UMFPACK's LU factorisation of one square CSC matrix, its symbolic and numeric handles owned
// and freed here, on every path out (an exception included), never by hand.
#pragma once
#include <umfpack.h>

#include <memory>

namespace apsolve {

class UmfpackLu {
public:
  // The arrays (column starts, row indices, values of an n x n matrix) must outlive the object.
  UmfpackLu(SuiteSparse_long n, const SuiteSparse_long* start, const SuiteSparse_long* index, const double* value)
      : n_(n), start_(start), index_(index), value_(value) {
    umfpack_dl_defaults(control_);
  }

  // Each returns UMFPACK's status; info() holds what the last call reported.
  // Symbolic analysis: info(UMFPACK_PEAK_MEMORY_ESTIMATE), info(UMFPACK_FLOPS_ESTIMATE) predict
  // the factorisation's cost.
  SuiteSparse_long analyse() {
    void* h = nullptr;
    const SuiteSparse_long st = umfpack_dl_symbolic(n_, n_, start_, index_, value_, &h, control_, info_);
    symbolic_.reset(h);
    return st;
  }
  // Numeric factorisation (after analyse); the symbolic analysis is freed once it has run.
  SuiteSparse_long factorise() {
    void* h = nullptr;
    const SuiteSparse_long st = umfpack_dl_numeric(start_, index_, value_, symbolic_.get(), &h, control_, info_);
    numeric_.reset(h);
    symbolic_.reset();
    return st;
  }
  // x <- A^-1 b (after factorise).
  SuiteSparse_long solve(double* x, const double* b) {
    return umfpack_dl_solve(UMFPACK_A, start_, index_, value_, x, b, numeric_.get(), control_, info_);
  }
  double info(int key) const { return info_[key]; }

private:
  struct FreeSymbolic {
    void operator()(void* h) const { umfpack_dl_free_symbolic(&h); }
  };
  struct FreeNumeric {
    void operator()(void* h) const { umfpack_dl_free_numeric(&h); }
  };
  SuiteSparse_long n_;
  const SuiteSparse_long *start_, *index_;
  const double* value_;
  double control_[UMFPACK_CONTROL], info_[UMFPACK_INFO] = {};
  std::unique_ptr<void, FreeSymbolic> symbolic_;
  std::unique_ptr<void, FreeNumeric> numeric_;
};

}  // namespace apsolve
