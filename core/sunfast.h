/* sunfast: optimised kernels for SUNDIALS' serial N_Vector, dense SUNMatrix and dense
 * SUNLinearSolver, for the drop models' small systems.
 *
 * Debian 12's libsundials 6.4.1 is built without compiler optimisation (its kernels keep every
 * loop counter on the stack), and on a 4-state system those kernels are most of the solver's
 * time. SUNDIALS lets a program supply the operations of its vectors, matrices and linear
 * solvers through their ops tables: this module puts compiled-here versions of the same
 * formulas (nvector_serial.c, sunmatrix_dense.c, sundials_dense.c's LU with partial pivoting)
 * into those tables. The contents, the IDs and every other library routine stay SUNDIALS' own;
 * clones inherit the tables. docs/performance.md gives the measured effect. */
#ifndef DROPTEST_SUNFAST_H
#define DROPTEST_SUNFAST_H

#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

/* Installs the vector kernels into v's ops table (shared by the clones made from v). */
void sunfast_vector(N_Vector v);

/* Installs the dense matrix and LU kernels into A's and LS's ops tables; LS must be a
 * SUNLinSol_Dense made for A. */
void sunfast_dense(SUNMatrix A, SUNLinearSolver LS);

#endif
