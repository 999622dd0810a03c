// The distributed engine's suites run under mpirun: every rank runs every test case in the
// same order, so collective calls inside them match up.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>
#include <petscsys.h>

int main(int argc, char** argv) {
  if (PetscInitializeNoArguments() != 0) return 3;
  doctest::Context context(argc, argv);
  const int rc = context.run();
  int any = 0;
  MPI_Allreduce(&rc, &any, 1, MPI_INT, MPI_MAX, PETSC_COMM_WORLD);
  PetscFinalize();
  return any;
}
