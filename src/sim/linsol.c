/* neckmon sim: the neck's block Newton matrix and its Schur-complement solver (see linsol.h).
 *
 * Per body j: x_j = state[13 j .. 13 j + 6], u_j = state[13 j + 7 .. 13 j + 12].
 *   set-up: LU of each 7 x 7 M_xx_j; Z_j = M_xx_j^-1 M_xu_j (7 x 6);
 *           S_ij = M_uu_ij - M_ux_ij Z_j over the coupled pairs (6 x 6 blocks of S, the rest 0);
 *           LU of S with partial pivoting.
 *   solve:  t_j = M_xx_j^-1 bx_j;  S u = bu - sum_j M_ux_ij t_j;  x_j = t_j - Z_j u_j.
 * All storage is made with the matrix and the solver; set-up and solve do not allocate. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <nvector/nvector_serial.h>

#include "sim/linsol.h"

#define NX 7  /* position-like states of a body: r q */
#define NU 6  /* velocity states: v w */
#define NB 13 /* NX + NU */

// ---------------------------------------------------------------- the block matrix

typedef struct {
    int nb, npair;
    int *pair;    /* nb x nb: index of the u-row block (i, j), -1 if not coupled */
    double *data; /* nb kinematic blocks (7 x 13), then npair u-row blocks (6 x 13) */
    size_t ndata;
} blockmat;

#define BM(A) ((blockmat *)(A)->content)

static SUNMatrix blockmat_new(int nb, const int *pair, int npair, SUNContext sun);

static SUNMatrix_ID blockmat_id(SUNMatrix A)
{
    (void)A;
    return SUNMATRIX_CUSTOM;
}

static SUNMatrix blockmat_clone(SUNMatrix A)
{
    return blockmat_new(BM(A)->nb, BM(A)->pair, BM(A)->npair, A->sunctx);
}

static void blockmat_destroy(SUNMatrix A)
{
    if (!A)
        return;
    if (A->content) {
        free(BM(A)->pair);
        free(BM(A)->data);
        free(A->content);
        A->content = NULL;
    }
    SUNMatFreeEmpty(A);
}

static int blockmat_zero(SUNMatrix A)
{
    memset(BM(A)->data, 0, BM(A)->ndata * sizeof *BM(A)->data);
    return 0;
}

// B = A (same structure)
static int blockmat_copy(SUNMatrix A, SUNMatrix B)
{
    if (BM(A)->ndata != BM(B)->ndata)
        return -1;
    memcpy(BM(B)->data, BM(A)->data, BM(A)->ndata * sizeof *BM(A)->data);
    return 0;
}

// A = c A + I
static int blockmat_scaleaddi(sunrealtype c, SUNMatrix A)
{
    blockmat *m = BM(A);
    for (size_t k = 0; k < m->ndata; k++)
        m->data[k] *= c;
    for (int i = 0; i < m->nb; i++) {
        double *K = nm_blockmat_kin(A, i), *U = nm_blockmat_acc(A, i, i);
        for (int r = 0; r < NX; r++)
            K[NB * r + r] += 1.0;
        for (int r = 0; r < NU; r++)
            U[NB * r + NX + r] += 1.0;
    }
    return 0;
}

static int blockmat_space(SUNMatrix A, long *lenrw, long *leniw)
{
    *lenrw = (long)BM(A)->ndata;
    *leniw = (long)BM(A)->nb * BM(A)->nb + 3;
    return 0;
}

static SUNMatrix blockmat_new(int nb, const int *pair, int npair, SUNContext sun)
{
    SUNMatrix A = SUNMatNewEmpty(sun);
    if (!A)
        return NULL;
    blockmat *m = calloc(1, sizeof *m);
    if (!m) {
        SUNMatFreeEmpty(A);
        return NULL;
    }
    A->content = m;
    m->nb = nb;
    m->npair = npair;
    m->ndata = (size_t)nb * NX * NB + (size_t)npair * NU * NB;
    m->pair = malloc((size_t)nb * nb * sizeof *m->pair);
    m->data = calloc(m->ndata, sizeof *m->data);
    if (!m->pair || !m->data) {
        blockmat_destroy(A);
        return NULL;
    }
    memcpy(m->pair, pair, (size_t)nb * nb * sizeof *m->pair);
    A->ops->getid = blockmat_id;
    A->ops->clone = blockmat_clone;
    A->ops->destroy = blockmat_destroy;
    A->ops->zero = blockmat_zero;
    A->ops->copy = blockmat_copy;
    A->ops->scaleaddi = blockmat_scaleaddi;
    A->ops->space = blockmat_space;
    return A;
}

SUNMatrix nm_blockmat(int nbody, const unsigned char *coupled, SUNContext sun)
{
    if (nbody < 1)
        return NULL;
    int *pair = malloc((size_t)nbody * nbody * sizeof *pair), np = 0;
    if (!pair)
        return NULL;
    for (int i = 0; i < nbody; i++)
        for (int j = 0; j < nbody; j++)
            pair[nbody * i + j] = (i == j || coupled[nbody * i + j]) ? np++ : -1;
    SUNMatrix A = blockmat_new(nbody, pair, np, sun);
    free(pair);
    return A;
}

double *nm_blockmat_kin(SUNMatrix A, int i)
{
    return BM(A)->data + (size_t)NX * NB * i;
}

double *nm_blockmat_acc(SUNMatrix A, int i, int j)
{
    const blockmat *m = BM(A);
    int p = m->pair[m->nb * i + j];
    return p < 0 ? NULL : m->data + (size_t)NX * NB * m->nb + (size_t)NU * NB * p;
}

int nm_blockmat_nbody(SUNMatrix A)
{
    return BM(A)->nb;
}

// ---------------------------------------------------------------- small dense LU

/* in-place LU of the row-major n x n matrix a with row pivoting; 0, or k + 1 at a zero pivot k.
 * ext[i] (scratch, n) tracks the end of row i's nonzeros, so that a banded matrix costs a band
 * factorisation; rows with a zero multiplier are skipped. */
static int lu_factor(double *a, int n, int *piv, int *ext)
{
    for (int i = 0; i < n; i++) {
        int e = n;
        while (e > 0 && a[i * n + e - 1] == 0.0)
            e--;
        ext[i] = e;
    }
    for (int k = 0; k < n; k++) {
        int p = k;
        double big = fabs(a[k * n + k]);
        for (int i = k + 1; i < n; i++)
            if (fabs(a[i * n + k]) > big) {
                big = fabs(a[i * n + k]);
                p = i;
            }
        piv[k] = p;
        if (big == 0.0)
            return k + 1;
        if (p != k) {
            for (int j = 0; j < n; j++) {
                double tmp = a[k * n + j];
                a[k * n + j] = a[p * n + j];
                a[p * n + j] = tmp;
            }
            int e = ext[k];
            ext[k] = ext[p];
            ext[p] = e;
        }
        double inv = 1.0 / a[k * n + k];
        const double *rk = a + k * n;
        int end = ext[k];
        for (int i = k + 1; i < n; i++) {
            double *ri = a + i * n;
            double lik = ri[k] *= inv;
            if (lik == 0.0)
                continue;
            for (int j = k + 1; j < end; j++)
                ri[j] -= lik * rk[j];
            if (ext[i] < end)
                ext[i] = end;
        }
    }
    return 0;
}

// a (n x n) transposed in place: lu_factor's row-major factors to the column-major lu_solve reads
static void transpose(double *a, int n)
{
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
            double tmp = a[i * n + j];
            a[i * n + j] = a[j * n + i];
            a[j * n + i] = tmp;
        }
}

/* solve (LU_j) x_j = b_j in place for m systems, the factors stored column-major: column by
 * column, each update a contiguous axpy (no chain of sums). The m systems go step by step in
 * turn: every b_j gets the same operations in the same order as alone, but their m chains of
 * dependent updates (each step waits on the one before) overlap in the processor instead of
 * following one another */
static void lu_solve_multi(const double *const *a, int n, const int *const *piv, double *const *b,
                           int m)
{
    for (int j = 0; j < m; j++)
        for (int k = 0; k < n; k++) {
            double tmp = b[j][piv[j][k]];
            b[j][piv[j][k]] = b[j][k];
            b[j][k] = tmp;
        }
    for (int k = 0; k < n; k++)
        for (int j = 0; j < m; j++) {
            const double *col = a[j] + k * n;
            double *bj = b[j], bk = bj[k];
            if (bk != 0.0)
                for (int i = k + 1; i < n; i++)
                    bj[i] -= col[i] * bk;
        }
    for (int k = n - 1; k >= 0; k--)
        for (int j = 0; j < m; j++) {
            const double *col = a[j] + k * n;
            double *bj = b[j], bk = bj[k] /= col[k];
            if (bk != 0.0)
                for (int i = 0; i < k; i++)
                    bj[i] -= col[i] * bk;
        }
}

/* the nonzero reach of each column of the column-major factors a (n x n): column k's L part
 * ends before row lend[k], its U part starts at row ustart[k] */
static void lu_reach(const double *a, int n, int *lend, int *ustart)
{
    for (int k = 0; k < n; k++) {
        const double *col = a + (size_t)k * n;
        int e = n, b = 0;
        while (e > k + 1 && col[e - 1] == 0.0)
            e--;
        while (b < k && col[b] == 0.0)
            b++;
        lend[k] = e;
        ustart[k] = b;
    }
}

/* one system, as lu_solve_multi but each column's update over its nonzero reach only (the
 * Schur complement of a chain of bodies is banded): the terms left out are products with 0 */
static void lu_solve_band(const double *a, int n, const int *piv, const int *lend,
                          const int *ustart, double *b)
{
    for (int k = 0; k < n; k++) {
        double tmp = b[piv[k]];
        b[piv[k]] = b[k];
        b[k] = tmp;
    }
    for (int k = 0; k < n; k++) {
        const double *col = a + (size_t)k * n;
        double bk = b[k];
        if (bk != 0.0)
            for (int i = k + 1; i < lend[k]; i++)
                b[i] -= col[i] * bk;
    }
    for (int k = n - 1; k >= 0; k--) {
        const double *col = a + (size_t)k * n;
        double bk = b[k] /= col[k];
        if (bk != 0.0)
            for (int i = ustart[k]; i < k; i++)
                b[i] -= col[i] * bk;
    }
}

// ---------------------------------------------------------------- the Schur solver

typedef struct {
    int nb, nu;
    double *S;     /* nu x nu, row-major; its LU after set-up, column-major */
    int *piv;      /* nu */
    int *lend, *ustart; /* nu each: the reach of the LU of S's columns (lu_reach) */
    double *Mxx;   /* nb blocks 7 x 7, row-major; their LU, column-major */
    int *pivx;     /* nb x 7 */
    int *ext;      /* scratch of lu_factor, max(nu, 7) */
    double *Z;     /* nb blocks 7 x 6 */
    double *t, *w; /* scratch: nb x 7, nu */
    double *cols;  /* the set-up's Z columns: nb x 6 columns of 7 (Z_b's column k at 6 b + k),
                      read by the solve */
    double *ut;    /* the set-up's M_ux blocks of the coupled pairs, transposed (7 x 6 each: column
                      k of the block contiguous), in row-block order, so that the solve's products
                      go six rows at a time */
    int *utj;      /* nb x nb: the column block of each, -1 ending a row block's list */
    const double **ma; /* nb x 6: the matrices, pivots and right-hand sides of lu_solve_multi */
    const int **mp;
    double **mb;
    long last_flag;
} schur;

#define SC(S) ((schur *)(S)->content)

static SUNLinearSolver_Type schur_type(SUNLinearSolver S)
{
    (void)S;
    return SUNLINEARSOLVER_DIRECT;
}

static SUNLinearSolver_ID schur_id(SUNLinearSolver S)
{
    (void)S;
    return SUNLINEARSOLVER_CUSTOM;
}

static int schur_initialize(SUNLinearSolver S)
{
    SC(S)->last_flag = SUNLS_SUCCESS;
    return SUNLS_SUCCESS;
}

// record and return a flag
static int schur_flag(schur *c, int flag)
{
    c->last_flag = flag;
    return flag;
}

// factor the body blocks, then the Schur complement
static int schur_setup(SUNLinearSolver LS, SUNMatrix A)
{
    schur *c = SC(LS);
    int nb = c->nb, nu = c->nu;
    if (SUNMatGetID(A) != SUNMATRIX_CUSTOM || nm_blockmat_nbody(A) != nb)
        return schur_flag(c, SUNLS_ILL_INPUT);
    // column k of Z_b = M_xx_b^-1 (column k of M_xu_b), every body's six solved side by side
    double (*cols)[NX] = (double(*)[NX])c->cols;
    const double **ca = c->ma;
    const int **cp = c->mp;
    double **cb = c->mb;
    for (int b = 0; b < nb; b++) {
        const double *K = nm_blockmat_kin(A, b);
        double *X = c->Mxx + NX * NX * b;
        for (int i = 0; i < NX; i++)
            memcpy(X + NX * i, K + NB * i, NX * sizeof *X);
        if (lu_factor(X, NX, c->pivx + NX * b, c->ext))
            return schur_flag(c, SUNLS_LUFACT_FAIL);
        transpose(X, NX);
        for (int k = 0; k < NU; k++) {
            int q = NU * b + k;
            for (int i = 0; i < NX; i++)
                cols[q][i] = K[NB * i + NX + k];
            ca[q] = X;
            cp[q] = c->pivx + NX * b;
            cb[q] = cols[q];
        }
    }
    lu_solve_multi(ca, NX, cp, cb, NU * nb);
    for (int b = 0; b < nb; b++)
        for (int k = 0; k < NU; k++)
            for (int i = 0; i < NX; i++)
                c->Z[NX * NU * b + NU * i + k] = cols[NU * b + k][i];
    // S = M_uu - M_ux Z over the coupled pairs, and their M_ux transposed for the solve
    memset(c->S, 0, (size_t)nu * nu * sizeof *c->S);
    double *ut = c->ut;
    for (int bi = 0; bi < nb; bi++) {
        int *list = c->utj + nb * bi, n = 0;
        for (int bj = 0; bj < nb; bj++) {
            const double *U = nm_blockmat_acc(A, bi, bj), *Z = c->Z + NX * NU * bj;
            if (!U)
                continue;
            for (int r = 0; r < NU; r++) {
                const double *Mux = U + NB * r;
                double *Srow = c->S + (size_t)(NU * bi + r) * nu + NU * bj;
                memcpy(Srow, Mux + NX, NU * sizeof *Srow);
                for (int i = 0; i < NX; i++)
                    for (int k = 0; k < NU; k++)
                        Srow[k] -= Mux[i] * Z[NU * i + k];
            }
            for (int k = 0; k < NX; k++)
                for (int r = 0; r < NU; r++)
                    *ut++ = U[NB * r + k];
            list[n++] = bj;
        }
        if (n < nb)
            list[n] = -1;
    }
    if (lu_factor(c->S, nu, c->piv, c->ext))
        return schur_flag(c, SUNLS_LUFACT_FAIL);
    transpose(c->S, nu);
    lu_reach(c->S, nu, c->lend, c->ustart);
    return schur_flag(c, SUNLS_SUCCESS);
}

// x = M^-1 b with the factors of the last set-up (x and b may be the same vector)
static int schur_solve(SUNLinearSolver LS, SUNMatrix A, N_Vector x, N_Vector b, sunrealtype tol)
{
    (void)tol;
    (void)A; // its blocks as of the set-up: c->ut
    schur *c = SC(LS);
    int nb = c->nb;
    const double *bv = N_VGetArrayPointer(b);
    double *xv = N_VGetArrayPointer(x);
    const double **ta = c->ma;
    const int **tp = c->mp;
    double **tb = c->mb;
    for (int j = 0; j < nb; j++) { // t_j = M_xx_j^-1 bx_j, the bodies' solves side by side
        double *t = c->t + NX * j;
        memcpy(t, bv + NB * j, NX * sizeof *t);
        ta[j] = c->Mxx + NX * NX * j;
        tp[j] = c->pivx + NX * j;
        tb[j] = t;
    }
    lu_solve_multi(ta, NX, tp, tb, nb);
    const double *ut = c->ut; // w = bu - M_ux t, each w[r]'s terms in the same order as before
    for (int i = 0; i < nb; i++) {
        double *w = c->w + NU * i;
        memcpy(w, bv + NB * i + NX, NU * sizeof *w);
        const int *list = c->utj + nb * i;
        for (int n = 0; n < nb && list[n] >= 0; n++, ut += NX * NU) {
            const double *t = c->t + NX * list[n];
            for (int k = 0; k < NX; k++)
                for (int r = 0; r < NU; r++)
                    w[r] -= ut[NU * k + r] * t[k];
        }
    }
    lu_solve_band(c->S, c->nu, c->piv, c->lend, c->ustart, c->w);
    const double (*zc)[NX] = (const double(*)[NX])c->cols; // Z's columns, as the set-up left them
    for (int j = 0; j < nb; j++) { // x_j = t_j - Z_j u_j, column by column
        const double *u = c->w + NU * j, *t = c->t + NX * j;
        double *xo = xv + NB * j;
        memcpy(xo, t, NX * sizeof *xo);
        for (int k = 0; k < NU; k++)
            for (int i = 0; i < NX; i++)
                xo[i] -= zc[NU * j + k][i] * u[k];
        memcpy(xo + NX, u, NU * sizeof *u);
    }
    return schur_flag(c, SUNLS_SUCCESS);
}

static sunindextype schur_last_flag(SUNLinearSolver S)
{
    return SC(S)->last_flag;
}

static void schur_content_free(schur *c)
{
    if (!c)
        return;
    free(c->S);
    free(c->piv);
    free(c->lend);
    free(c->Mxx);
    free(c->pivx);
    free(c->ext);
    free(c->Z);
    free(c->ut);
    free(c->utj);
    free(c->t);
    free(c->cols);
    free((void *)c->ma);
    free((void *)c->mp);
    free(c->mb);
    free(c);
}

static int schur_free(SUNLinearSolver S)
{
    if (!S)
        return SUNLS_SUCCESS;
    schur_content_free(SC(S));
    S->content = NULL;
    SUNLinSolFreeEmpty(S);
    return SUNLS_SUCCESS;
}

SUNLinearSolver nm_linsol_schur(int nbody, SUNContext sun)
{
    if (nbody < 1)
        return NULL;
    schur *c = calloc(1, sizeof *c);
    if (!c)
        return NULL;
    c->nb = nbody;
    c->nu = NU * nbody;
    size_t nu = (size_t)c->nu, nb = (size_t)nbody;
    c->S = malloc(nu * nu * sizeof *c->S);
    c->piv = malloc(nu * sizeof *c->piv);
    c->lend = malloc(2 * nu * sizeof *c->lend);
    c->Mxx = malloc(nb * NX * NX * sizeof *c->Mxx);
    c->pivx = malloc(nb * NX * sizeof *c->pivx);
    c->ext = malloc((nu > NX ? nu : NX) * sizeof *c->ext);
    c->Z = malloc(nb * NX * NU * sizeof *c->Z);
    c->ut = malloc(nb * nb * NX * NU * sizeof *c->ut);
    c->utj = malloc(nb * nb * sizeof *c->utj);
    c->cols = malloc(nb * NX * NU * sizeof *c->cols);
    c->ma = malloc(nb * NU * sizeof *c->ma);
    c->mp = malloc(nb * NU * sizeof *c->mp);
    c->mb = malloc(nb * NU * sizeof *c->mb);
    c->t = malloc((nb * NX + nu) * sizeof *c->t);
    SUNLinearSolver S = (c->S && c->piv && c->lend && c->Mxx && c->pivx && c->ext && c->Z &&
                         c->ut && c->utj && c->t &&
                         c->cols && c->ma && c->mp && c->mb)
                            ? SUNLinSolNewEmpty(sun) : NULL;
    if (!S) {
        schur_content_free(c);
        return NULL;
    }
    c->w = c->t + nb * NX;
    c->ustart = c->lend + nu;
    S->content = c;
    S->ops->gettype = schur_type;
    S->ops->getid = schur_id;
    S->ops->initialize = schur_initialize;
    S->ops->setup = schur_setup;
    S->ops->solve = schur_solve;
    S->ops->lastflag = schur_last_flag;
    S->ops->free = schur_free;
    return S;
}
