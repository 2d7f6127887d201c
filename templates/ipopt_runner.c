/* The runner: IPOPT's C interface fed directly by a generated library's entry points (CasADi's calling
 * convention, called through function pointers), with no interpreter between IPOPT and the generated code.
 * It is independent of the problem, so one compiled copy serves every spec.
 *
 * The Hessian shift. IPOPT first factorises the KKT matrix with the exact Hessian W; when its inertia is
 * wrong (a nonconvex W) it factorises again with W + delta_w I for growing delta_w. On a humanoid that happens
 * in most iterations, so most iterations factorise two or three times. With `shift` on, the runner adds
 * sigma I to W itself: sigma is what IPOPT's last step needed in all (its own delta_w, reported to the
 * intermediate callback, plus the runner's sigma then), and it shrinks by `shift_decrease` in every
 * iteration that needed nothing more, so the first factorisation usually has the right inertia and sigma
 * vanishes where W is convex on the constraints' null space. The shift changes only the step: IPOPT's
 * convergence test (primal and dual infeasibility, complementarity) uses no second derivatives, so a point it
 * accepts satisfies the same KKT conditions to the same tolerances with or without it.
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "IpStdCInterface.h"

typedef long long hc_int;
typedef int (*hc_fn)(const double **arg, double **res, hc_int *iw, double *w, int mem);
/* the per-iteration report to the caller: a non-zero return stops IPOPT */
typedef int (*hc_report)(int iteration, double objective, double violation, double inf_du, double mu,
                         double regularization, double shift, int restoration);

typedef struct {
  int n_x, n_g;
  hc_fn f, g, grad_f, jac_g, hess_l;
  const hc_int *jac_sp, *hess_sp; /* CasADi CCS: nrow, ncol, colind[ncol + 1], row[nnz] */
  const double *p;                /* the runtime parameters */
  const double *g_lb, *g_ub;      /* for the violation reported per iteration */
  const double **arg;             /* the calling convention's work arrays, each of the largest size that */
  double **res;                   /* the five functions ask for (their _work entry points) */
  hc_int *iw;
  double *w;
  double *g_buf;                  /* n_g: the constraints of the current iterate */
  double shift_decrease;          /* 0: no shift */
  double shift_max;
  hc_report report;
  /* outputs */
  double sigma;                   /* the shift added in the latest Hessian */
  double function_time_s;
  int evaluations[5];             /* f, g, grad_f, jac_g, hess_l */
  int iterations, shifted_iterations;
  IpoptProblem ipopt;
} hc_problem;

static double now(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int call(hc_problem *pb, int which, hc_fn fn, const double **arg, double **res)
{
  double t0 = now();
  int status, i;
  for (i = 0; i < 4; ++i) pb->arg[i] = arg[i];
  for (i = 0; i < 2; ++i) pb->res[i] = res[i];
  status = fn(pb->arg, pb->res, pb->iw, pb->w, 0);
  pb->function_time_s += now() - t0;
  pb->evaluations[which] += 1;
  return status == 0;
}

static bool eval_f(ipindex n, ipnumber *x, bool new_x, ipnumber *obj, UserDataPtr data)
{
  hc_problem *pb = data;
  const double *arg[4] = {x, pb->p, 0, 0};
  double *res[2] = {obj, 0};
  (void)n; (void)new_x;
  return call(pb, 0, pb->f, arg, res);
}

static bool eval_grad_f(ipindex n, ipnumber *x, bool new_x, ipnumber *grad, UserDataPtr data)
{
  hc_problem *pb = data;
  double f;
  const double *arg[4] = {x, pb->p, 0, 0};
  double *res[2] = {&f, grad};
  (void)n; (void)new_x;
  return call(pb, 2, pb->grad_f, arg, res);
}

static bool eval_g(ipindex n, ipnumber *x, bool new_x, ipindex m, ipnumber *g, UserDataPtr data)
{
  hc_problem *pb = data;
  const double *arg[4] = {x, pb->p, 0, 0};
  double *res[2] = {g, 0};
  (void)n; (void)new_x; (void)m;
  return call(pb, 1, pb->g, arg, res);
}

/* the pattern of a CCS matrix as IPOPT's triplets; `swap` gives an upper triangle as the lower one */
static void triplets(const hc_int *sp, int swap, ipindex *rows, ipindex *cols)
{
  hc_int ncol = sp[1], j, k;
  const hc_int *colind = sp + 2, *row = sp + 3 + ncol;
  for (j = 0; j < ncol; ++j)
    for (k = colind[j]; k < colind[j + 1]; ++k) {
      rows[k] = (ipindex)(swap ? j : row[k]);
      cols[k] = (ipindex)(swap ? row[k] : j);
    }
}

static hc_int nnz(const hc_int *sp) { return sp[2 + sp[1]]; }

static bool eval_jac_g(ipindex n, ipnumber *x, bool new_x, ipindex m, ipindex nele, ipindex *rows, ipindex *cols,
                       ipnumber *values, UserDataPtr data)
{
  hc_problem *pb = data;
  (void)n; (void)new_x; (void)m; (void)nele;
  if (!values) {
    triplets(pb->jac_sp, 0, rows, cols);
    return true;
  }
  {
    const double *arg[4] = {x, pb->p, 0, 0};
    double *res[2] = {0, values};
    return call(pb, 3, pb->jac_g, arg, res);
  }
}

/* the Hessian's own non-zeros, then (with the shift) one diagonal entry per variable, which IPOPT adds to
   whatever the same position already holds */
static bool eval_h(ipindex n, ipnumber *x, bool new_x, ipnumber obj_factor, ipindex m, ipnumber *lambda,
                   bool new_lambda, ipindex nele, ipindex *rows, ipindex *cols, ipnumber *values,
                   UserDataPtr data)
{
  hc_problem *pb = data;
  hc_int h = nnz(pb->hess_sp), i;
  (void)new_x; (void)m; (void)new_lambda; (void)nele;
  if (!values) {
    triplets(pb->hess_sp, 1, rows, cols);
    if (pb->shift_decrease > 0)
      for (i = 0; i < n; ++i) rows[h + i] = cols[h + i] = (ipindex)i;
    return true;
  }
  {
    const double *arg[4] = {x, pb->p, &obj_factor, lambda};
    double *res[2] = {values, 0};
    if (!call(pb, 4, pb->hess_l, arg, res)) return false;
    if (pb->shift_decrease > 0)
      for (i = 0; i < n; ++i) values[h + i] = pb->sigma;
    return true;
  }
}

static bool intermediate(ipindex mode, ipindex iteration, ipnumber objective, ipnumber inf_pr, ipnumber inf_du,
                         ipnumber mu, ipnumber d_norm, ipnumber regularization, ipnumber alpha_du,
                         ipnumber alpha_pr, ipindex ls_trials, UserDataPtr data)
{
  hc_problem *pb = data;
  double violation = inf_pr, sigma = pb->sigma;
  int i;
  (void)d_norm; (void)alpha_du; (void)alpha_pr; (void)ls_trials;
  pb->iterations = (int)iteration;
  /* the violation against the NLP's own bounds, unscaled (IPOPT's inf_pr is in its scaled problem); in the
     restoration phase IPOPT's current iterate is that of the restoration problem, so inf_pr stands */
  if (mode == 0 && pb->n_g > 0 &&
      GetIpoptCurrentIterate(pb->ipopt, false, pb->n_x, NULL, NULL, NULL, pb->n_g, pb->g_buf, NULL)) {
    violation = 0.0;
    for (i = 0; i < pb->n_g; ++i) {
      double v = fmax(pb->g_lb[i] - pb->g_buf[i], pb->g_buf[i] - pb->g_ub[i]);
      if (v > violation) violation = v;
    }
  }
  if (pb->shift_decrease > 0) {
    /* `regularization` is the delta_w IPOPT added on top of sigma for the step that led here. The restoration
       phase solves another problem, whose regularisation says nothing about this one's: no shift there. A
       delta_w beyond shift_max is not curvature that a shift could carry over (IPOPT raises delta_w that far
       when the constraints' Jacobian is degenerate, with its own delta_c): it is left to IPOPT. */
    if (mode != 0)
      pb->sigma = 0.0;
    else if (regularization > 0) {
      pb->sigma = sigma + regularization <= pb->shift_max ? sigma + regularization : 0.0;
      pb->shifted_iterations += 1;
    } else {
      pb->sigma = sigma * pb->shift_decrease;
      if (pb->sigma < 1e-12) pb->sigma = 0.0;
    }
  }
  if (pb->report)
    return pb->report((int)iteration, objective, violation, inf_du, mu, regularization, sigma, (int)mode) == 0;
  return true;
}

/* A solve in three calls: create, set options (each refused one returns false: the caller retries an integer
   as a number, with IPOPT's console output captured), run (which frees the problem). */
int hc_ipopt_create(hc_problem *pb, const double *x_lb, const double *x_ub)
{
  hc_int h = nnz(pb->hess_sp) + (pb->shift_decrease > 0 ? pb->n_x : 0);
  pb->ipopt = CreateIpoptProblem(pb->n_x, (double *)x_lb, (double *)x_ub, pb->n_g, (double *)pb->g_lb,
                                 (double *)pb->g_ub, (ipindex)nnz(pb->jac_sp), (ipindex)h, 0, eval_f, eval_g,
                                 eval_grad_f, eval_jac_g, eval_h);
  if (!pb->ipopt) return 0;
  SetIntermediateCallback(pb->ipopt, intermediate);
  return 1;
}

/* kind 0: a string, 1: an integer, 2: a number */
int hc_ipopt_option(hc_problem *pb, const char *name, int kind, const char *str, double num)
{
  if (kind == 0) return AddIpoptStrOption(pb->ipopt, (char *)name, (char *)str);
  if (kind == 1) return AddIpoptIntOption(pb->ipopt, (char *)name, (ipindex)num);
  return AddIpoptNumOption(pb->ipopt, (char *)name, num);
}

void hc_ipopt_free(hc_problem *pb)
{
  if (pb->ipopt) FreeIpoptProblem(pb->ipopt);
  pb->ipopt = NULL;
}

/* IPOPT's ApplicationReturnStatus */
int hc_ipopt_run(hc_problem *pb, double *x, double *g, double *obj, double *mult_g, double *mult_x_l,
                 double *mult_x_u)
{
  enum ApplicationReturnStatus status = IpoptSolve(pb->ipopt, x, g, obj, mult_g, mult_x_l, mult_x_u, pb);
  hc_ipopt_free(pb);
  return (int)status;
}
