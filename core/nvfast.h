/* nvfast: optimised kernels for SUNDIALS' serial N_Vector on the drop models' small vectors.
 *
 * Debian 12's libsundials 6.4.1 is built without compiler optimisation (its N_Vector kernels
 * keep every loop counter on the stack), and on a 4-state system those kernels are most of the
 * solver's time. SUNDIALS lets a program supply a vector's operations through its ops table:
 * this module puts compiled-here versions of the same formulas into a serial vector's table.
 * The content, the vector ID and every other library routine stay SUNDIALS' own; clones
 * inherit the table. docs/performance.md gives the measured effect. */
#ifndef DROPTEST_NVFAST_H
#define DROPTEST_NVFAST_H

#include <nvector/nvector_serial.h>

/* Installs the kernels into v's ops table (shared by the clones made from v afterwards). */
void nvfast_install(N_Vector v);

#endif
