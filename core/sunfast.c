#include "sunfast.h"

#include <math.h>

/* The formulas are those of SUNDIALS' nvector_serial.c, written for the compiler to optimise. */
#define LEN(v)  NV_LENGTH_S(v)
#define DATA(v) NV_DATA_S(v)

static void linear_sum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z)
{
    sunindextype n = LEN(x);
    const realtype *xd = DATA(x), *yd = DATA(y);
    realtype *zd = DATA(z);
    for (sunindextype i = 0; i < n; i++)
        zd[i] = a * xd[i] + b * yd[i];
}

static void vconst(realtype c, N_Vector z)
{
    for (sunindextype i = 0; i < LEN(z); i++)
        DATA(z)[i] = c;
}

static void prod(N_Vector x, N_Vector y, N_Vector z)
{
    for (sunindextype i = 0; i < LEN(x); i++)
        DATA(z)[i] = DATA(x)[i] * DATA(y)[i];
}

static void vdiv(N_Vector x, N_Vector y, N_Vector z)
{
    for (sunindextype i = 0; i < LEN(x); i++)
        DATA(z)[i] = DATA(x)[i] / DATA(y)[i];
}

static void scale(realtype c, N_Vector x, N_Vector z)
{
    for (sunindextype i = 0; i < LEN(x); i++)
        DATA(z)[i] = c * DATA(x)[i];
}

static void vabs(N_Vector x, N_Vector z)
{
    for (sunindextype i = 0; i < LEN(x); i++)
        DATA(z)[i] = fabs(DATA(x)[i]);
}

static void inv(N_Vector x, N_Vector z)
{
    for (sunindextype i = 0; i < LEN(x); i++)
        DATA(z)[i] = 1.0 / DATA(x)[i];
}

static void add_const(N_Vector x, realtype b, N_Vector z)
{
    for (sunindextype i = 0; i < LEN(x); i++)
        DATA(z)[i] = DATA(x)[i] + b;
}

static realtype dot_prod(N_Vector x, N_Vector y)
{
    realtype sum = 0.0;
    for (sunindextype i = 0; i < LEN(x); i++)
        sum += DATA(x)[i] * DATA(y)[i];
    return sum;
}

static realtype max_norm(N_Vector x)
{
    realtype m = 0.0;
    for (sunindextype i = 0; i < LEN(x); i++)
        m = fmax(m, fabs(DATA(x)[i]));
    return m;
}

static realtype wsqr_sum(N_Vector x, N_Vector w)
{
    realtype sum = 0.0;
    for (sunindextype i = 0; i < LEN(x); i++) {
        realtype p = DATA(x)[i] * DATA(w)[i];
        sum += p * p;
    }
    return sum;
}

static realtype wsqr_sum_mask(N_Vector x, N_Vector w, N_Vector id)
{
    realtype sum = 0.0;
    for (sunindextype i = 0; i < LEN(x); i++) {
        if (DATA(id)[i] > 0.0) {
            realtype p = DATA(x)[i] * DATA(w)[i];
            sum += p * p;
        }
    }
    return sum;
}

static realtype wrms_norm(N_Vector x, N_Vector w)
{
    return sqrt(wsqr_sum(x, w) / (realtype)LEN(x));
}

static realtype wrms_norm_mask(N_Vector x, N_Vector w, N_Vector id)
{
    return sqrt(wsqr_sum_mask(x, w, id) / (realtype)LEN(x));
}

static realtype vmin(N_Vector x)
{
    realtype m = DATA(x)[0];
    for (sunindextype i = 1; i < LEN(x); i++)
        m = fmin(m, DATA(x)[i]);
    return m;
}

static realtype wl2_norm(N_Vector x, N_Vector w)
{
    return sqrt(wsqr_sum(x, w));
}

static realtype l1_norm(N_Vector x)
{
    realtype sum = 0.0;
    for (sunindextype i = 0; i < LEN(x); i++)
        sum += fabs(DATA(x)[i]);
    return sum;
}

static void compare(realtype c, N_Vector x, N_Vector z)
{
    for (sunindextype i = 0; i < LEN(x); i++)
        DATA(z)[i] = fabs(DATA(x)[i]) >= c ? 1.0 : 0.0;
}

static booleantype inv_test(N_Vector x, N_Vector z)
{
    booleantype ok = SUNTRUE;
    for (sunindextype i = 0; i < LEN(x); i++) {
        if (DATA(x)[i] == 0.0)
            ok = SUNFALSE;
        else
            DATA(z)[i] = 1.0 / DATA(x)[i];
    }
    return ok;
}

/* z = sum c_j x_j, added in the order j = 0, 1, ... as nvector_serial.c does, but element by
 * element, so each sum stays in a register (CVodeGetDky's interpolation, up to order 5, is
 * the common call): the same operations in the same order, the same bits. */
static int linear_combination(int nv, realtype *c, N_Vector *x, N_Vector z)
{
    sunindextype n = LEN(z);
    realtype *zd = DATA(z);
    int alias = 0;
    for (int j = 1; j < nv; j++)
        alias |= x[j] == z;
    if (nv <= 6 && !alias) {
        /* c_0 x_0 is x_0 when c_0 is 1 (a product by 1 is exact), as the in-place case skips */
        const realtype *x0 = DATA(x[0]), *x1 = nv > 1 ? DATA(x[1]) : NULL,
                       *x2 = nv > 2 ? DATA(x[2]) : NULL, *x3 = nv > 3 ? DATA(x[3]) : NULL,
                       *x4 = nv > 4 ? DATA(x[4]) : NULL, *x5 = nv > 5 ? DATA(x[5]) : NULL;
        const realtype c0 = c[0], c1 = nv > 1 ? c[1] : 0.0, c2 = nv > 2 ? c[2] : 0.0,
                       c3 = nv > 3 ? c[3] : 0.0, c4 = nv > 4 ? c[4] : 0.0, c5 = nv > 5 ? c[5] : 0.0;
        switch (nv) {
        case 1:
            for (sunindextype i = 0; i < n; i++)
                zd[i] = c0 * x0[i];
            return 0;
        case 2:
            for (sunindextype i = 0; i < n; i++)
                zd[i] = c0 * x0[i] + c1 * x1[i];
            return 0;
        case 3:
            for (sunindextype i = 0; i < n; i++)
                zd[i] = c0 * x0[i] + c1 * x1[i] + c2 * x2[i];
            return 0;
        case 4:
            for (sunindextype i = 0; i < n; i++)
                zd[i] = c0 * x0[i] + c1 * x1[i] + c2 * x2[i] + c3 * x3[i];
            return 0;
        case 5:
            for (sunindextype i = 0; i < n; i++)
                zd[i] = c0 * x0[i] + c1 * x1[i] + c2 * x2[i] + c3 * x3[i] + c4 * x4[i];
            return 0;
        default:
            for (sunindextype i = 0; i < n; i++)
                zd[i] = c0 * x0[i] + c1 * x1[i] + c2 * x2[i] + c3 * x3[i] + c4 * x4[i] + c5 * x5[i];
            return 0;
        }
    }
    if (x[0] == z) {
        if (c[0] != 1.0)
            for (sunindextype i = 0; i < n; i++)
                zd[i] *= c[0];
    } else {
        const realtype *xd = DATA(x[0]);
        for (sunindextype i = 0; i < n; i++)
            zd[i] = c[0] * xd[i];
    }
    for (int j = 1; j < nv; j++) {
        const realtype *xd = DATA(x[j]);
        for (sunindextype i = 0; i < n; i++)
            zd[i] += c[j] * xd[i];
    }
    return 0;
}

static int scale_add_multi(int nv, realtype *a, N_Vector x, N_Vector *y, N_Vector *z)
{
    sunindextype n = LEN(x);
    const realtype *xd = DATA(x);
    for (int j = 0; j < nv; j++) {
        const realtype *yd = DATA(y[j]);
        realtype *zd = DATA(z[j]);
        for (sunindextype i = 0; i < n; i++)
            zd[i] = a[j] * xd[i] + yd[i];
    }
    return 0;
}

static int dot_prod_multi(int nv, N_Vector x, N_Vector *y, realtype *d)
{
    for (int j = 0; j < nv; j++)
        d[j] = dot_prod(x, y[j]);
    return 0;
}

void sunfast_vector(N_Vector v)
{
    N_Vector_Ops o = v->ops;
    o->nvlinearsum = linear_sum;
    o->nvconst = vconst;
    o->nvprod = prod;
    o->nvdiv = vdiv;
    o->nvscale = scale;
    o->nvabs = vabs;
    o->nvinv = inv;
    o->nvaddconst = add_const;
    o->nvdotprod = dot_prod;
    o->nvmaxnorm = max_norm;
    o->nvwrmsnorm = wrms_norm;
    o->nvwrmsnormmask = wrms_norm_mask;
    o->nvmin = vmin;
    o->nvwl2norm = wl2_norm;
    o->nvl1norm = l1_norm;
    o->nvcompare = compare;
    o->nvinvtest = inv_test;
    o->nvlinearcombination = linear_combination;
    o->nvscaleaddmulti = scale_add_multi;
    o->nvdotprodmulti = dot_prod_multi;
    o->nvdotprodlocal = dot_prod;
    o->nvmaxnormlocal = max_norm;
    o->nvminlocal = vmin;
    o->nvl1normlocal = l1_norm;
    o->nvinvtestlocal = inv_test;
    o->nvwsqrsumlocal = wsqr_sum;
    o->nvwsqrsummasklocal = wsqr_sum_mask;
}

/* ---- dense matrix: column-major, SM_COLUMN_D(A, j) is column j ------------------------- */

static int mat_zero(SUNMatrix A)
{
    realtype *d = SM_DATA_D(A);
    for (sunindextype i = 0; i < SM_LDATA_D(A); i++)
        d[i] = 0.0;
    return SUNMAT_SUCCESS;
}

static int mat_copy(SUNMatrix A, SUNMatrix B)
{
    if (SM_ROWS_D(A) != SM_ROWS_D(B) || SM_COLUMNS_D(A) != SM_COLUMNS_D(B)) return SUNMAT_ILL_INPUT;
    const realtype *a = SM_DATA_D(A);
    realtype *b = SM_DATA_D(B);
    for (sunindextype i = 0; i < SM_LDATA_D(A); i++)
        b[i] = a[i];
    return SUNMAT_SUCCESS;
}

/* A = c A + I */
static int mat_scale_add_i(realtype c, SUNMatrix A)
{
    sunindextype m = SM_ROWS_D(A), n = SM_COLUMNS_D(A);
    for (sunindextype j = 0; j < n; j++) {
        realtype *col = SM_COLUMN_D(A, j);
        for (sunindextype i = 0; i < m; i++)
            col[i] *= c;
        if (j < m) col[j] += 1.0;
    }
    return SUNMAT_SUCCESS;
}

/* ---- dense LU with partial pivoting: the algorithm of SUNDlsMat_denseGETRF/GETRS ---------- */

static int lu_setup(SUNLinearSolver S, SUNMatrix A)
{
    SUNLinearSolverContent_Dense c = S->content;
    sunindextype n = SM_COLUMNS_D(A);
    realtype **a = SM_COLS_D(A);
    sunindextype *p = c->pivots;
    for (sunindextype k = 0; k < n; k++) {
        realtype *ck = a[k];
        sunindextype l = k;
        for (sunindextype i = k + 1; i < n; i++)
            if (fabs(ck[i]) > fabs(ck[l])) l = i;
        p[k] = l;
        if (ck[l] == 0.0) {
            c->last_flag = k + 1;
            return SUNLS_LUFACT_FAIL; /* recoverable: CVODE retries with a smaller step */
        }
        if (l != k)
            for (sunindextype j = 0; j < n; j++) {
                realtype t = a[j][l];
                a[j][l] = a[j][k];
                a[j][k] = t;
            }
        realtype mult = 1.0 / ck[k];
        for (sunindextype i = k + 1; i < n; i++)
            ck[i] *= mult;
        for (sunindextype j = k + 1; j < n; j++) {
            realtype *cj = a[j], akj = cj[k];
            if (akj != 0.0)
                for (sunindextype i = k + 1; i < n; i++)
                    cj[i] -= akj * ck[i];
        }
    }
    c->last_flag = SUNLS_SUCCESS;
    return SUNLS_SUCCESS;
}

static int lu_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, realtype tol)
{
    (void)tol;
    SUNLinearSolverContent_Dense c = S->content;
    sunindextype n = SM_COLUMNS_D(A);
    realtype **a = SM_COLS_D(A);
    const sunindextype *p = c->pivots;
    realtype *xd = NV_DATA_S(x);
    if (x != b)
        for (sunindextype i = 0; i < n; i++)
            xd[i] = NV_DATA_S(b)[i];
    for (sunindextype k = 0; k < n; k++) {
        sunindextype pk = p[k];
        if (pk != k) {
            realtype t = xd[k];
            xd[k] = xd[pk];
            xd[pk] = t;
        }
    }
    for (sunindextype k = 0; k < n - 1; k++) /* L y = P b, unit lower triangle */
        for (sunindextype i = k + 1; i < n; i++)
            xd[i] -= a[k][i] * xd[k];
    for (sunindextype k = n - 1; k >= 0; k--) { /* U x = y */
        xd[k] /= a[k][k];
        for (sunindextype i = 0; i < k; i++)
            xd[i] -= a[k][i] * xd[k];
    }
    c->last_flag = SUNLS_SUCCESS;
    return SUNLS_SUCCESS;
}

void sunfast_dense(SUNMatrix A, SUNLinearSolver LS)
{
    A->ops->zero = mat_zero;
    A->ops->copy = mat_copy;
    A->ops->scaleaddi = mat_scale_add_i;
    LS->ops->setup = lu_setup;
    LS->ops->solve = lu_solve;
}
