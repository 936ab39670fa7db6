/* diagnose / residual statistics — tests on residual series r_t = recorded minus simulated
 * bearing temperature, sampled once a minute over days: strongly autocorrelated (lag-1
 * correlation 0.95..0.999), with missing samples as NaN. Nothing here fills a gap, except the
 * cumulated periodogram, which puts the mean in the gaps for that whiteness test only.
 * Every p-value is meant to stay valid for such data: the bias and the regression tests
 * prewhiten with an autoregressive filter before any Newey-West step, the change-point
 * search works on block means with the block series' long-run variance.
 *
 *   diag_summary_compute   bias, RMSE, autocorrelation-corrected SE of the bias, p-value
 *   diag_ljung_box         portmanteau test on the autocorrelations (Ljung & Box 1978)
 *   diag_cumper_test       cumulated periodogram test of whiteness (Durbin 1969)
 *   diag_ar_fit            AR(p) by conditional least squares, order by BIC
 *   diag_regress           y on k regressors by feasible GLS (AR prewhitening) + HAC SEs
 *   diag_slope_test        y on one x, diag_regime_test  mean in a mask vs the rest
 *   diag_cp_pelt           mean-shift change points on block means (PELT, Killick 2012)
 *   diag_cp_cusum          the single most likely mean shift (CUSUM, Kolmogorov p-value)
 *
 * Arrays are indexed by sample (one per minute for the intended data, but nothing assumes
 * the spacing); a non-finite value is a missing sample. Lags are in samples of the original
 * index, so a gap never joins the samples on its two sides into a pair. Every function
 * returns HB_OK or a negative HB_ERR_* with a message in err: HB_ERR_VALUE for bad
 * arguments or too few valid samples, HB_ERR_NUMERIC for collinear regressors, HB_ERR_MEM.
 * Results are written only on success. */
#ifndef HOTBOX_DIAGNOSE_H
#define HOTBOX_DIAGNOSE_H

#include "core/core.h"

/* ---- summary and bias test (diag_stats.c) ---------------------------------------------
 * bias = mean of the valid r_t, rmse = sqrt(mean r_t^2), sd = sample standard deviation.
 * The SE of the bias is sqrt(lrv / n_valid) with lrv the long-run variance (the spectral
 * density at frequency 0 times 2 pi) by AR(1) prewhitening (Andrews & Monahan 1992): fit
 * d_t = phi d_{t-1} + e_t to the demeaned series over pairs of valid neighbours, a
 * Newey-West (1987) Bartlett estimate of the long-run variance of e_t with Andrews' (1991)
 * AR(1) plug-in bandwidth, recoloured by 1 / (1 - phi)^2. phi is not capped at 0.97 as
 * Andrews & Monahan suggest (minute data have phi ~ 0.98..0.995; a cap would halve the
 * variance), only at 0.9999.
 * p_bias is two-sided from a t distribution with df = 2 / Var(log lrv) (Satterthwaite), the
 * delta-method variance Var(log lrv) = 4 Var(phi) / (1 - phi)^2 + max(2, 4 S / 3) / n_e
 * with Var(phi) = (1 - phi^2) / n_e, S the bandwidth and n_e the prewhitened pairs: about
 * half the effective sample size n (1 - phi) / (1 + phi), so a series of 4000 minutes with
 * phi = 0.98 is tested with ~20 degrees of freedom instead of a normal quantile. */
typedef struct diag_summary {
  hb_int n;         /* samples given */
  hb_int n_valid;   /* finite samples */
  double bias;      /* mean */
  double rmse;      /* root mean square */
  double sd;        /* standard deviation (n_valid - 1) */
  double phi;       /* AR(1) coefficient of the demeaned series (prewhitening filter) */
  double lrv;       /* long-run variance (units of r squared) */
  double bandwidth; /* Bartlett bandwidth on the prewhitened series (lags < bandwidth) */
  double n_eff;     /* n_valid sd^2 / lrv: samples worth of independent information */
  double se_bias;   /* sqrt(lrv / n_valid) */
  double t, df;     /* bias / se_bias and its degrees of freedom */
  double p_bias;    /* two-sided p-value of bias != 0 */
} diag_summary;

/* Needs >= 3 valid samples and at least one pair of valid neighbours. */
int diag_summary_compute(const double *r, hb_int n, diag_summary *s, hb_error *err);

/* ---- whiteness tests (diag_stats.c) -------------------------------------------------- */
typedef struct diag_whiteness {
  double stat;   /* Q (Ljung-Box) or D (cumulated periodogram) */
  double df;     /* chi-square dof (Ljung-Box) / number of periodogram ordinates - 1 */
  double p;      /* p-value of the null "white noise" */
  hb_int n_used; /* valid samples (Ljung-Box) / samples in the transform (periodogram) */
  int lags_used; /* lags with at least one pair (Ljung-Box) */
} diag_whiteness;

/* Ljung & Box (1978) Q = n_v (n_v + 2) sum_{k=1..h} r_k^2 / n_k, r_k = sum over the n_k
 * pairs (t, t+k) with both samples valid of d_t d_{t+k}, divided by sum d_t^2 over all n_v
 * valid samples (d = x - mean). Without gaps n_k = n - k and this is the textbook Q; with
 * gaps each r_k^2 is weighted by its own number of pairs. p = P(chi2_{h' - n_fitted} > Q),
 * h' = lags with n_k > 0; n_fitted = ARMA parameters fitted to produce x (0 for raw
 * residuals). Needs lags >= 1, h' - n_fitted >= 1. */
int diag_ljung_box(const double *x, hb_int n, int lags, int n_fitted, diag_whiteness *w,
                   hb_error *err);

/* Cumulated periodogram test (Bartlett 1955, Durbin 1969): on x from its first to its last
 * valid sample, demeaned, with the MEAN PUT IN THE GAPS (zero deviation: the filled series
 * stays uncorrelated when x is white, so the null distribution holds; the longest gap-free
 * run would throw away almost everything when single minutes are missing). Periodogram
 * I_j = |FFT_j|^2 (FFTW) at the Fourier frequencies j = 1..m, m = floor((N - 1) / 2),
 * S_j = sum_{i<=j} I_i / sum I; under white Gaussian noise S_1..S_{m-1} are distributed as
 * uniform order statistics, so stat = the Kolmogorov-Smirnov distance D of S_j from j/(m-1)
 * and p = diag_kolmogorov_q((sqrt(M) + 0.12 + 0.11 / sqrt(M)) D), M = m - 1 (Stephens 1970).
 * Needs >= 16 samples in the span and >= 4 valid ones. Plans an FFT (FFTW_ESTIMATE): not
 * to be called from several threads at once (the FFTW planner is not thread-safe). */
int diag_cumper_test(const double *x, hb_int n, diag_whiteness *w, hb_error *err);

/* Kolmogorov distribution tail Q(lambda) = P(sup |B(t)| > lambda), B a Brownian bridge:
 * 2 sum_k (-1)^(k-1) exp(-2 k^2 lambda^2), or 1 - sqrt(2 pi)/lambda sum_k
 * exp(-(2k-1)^2 pi^2 / (8 lambda^2)) for lambda < 1.18 (both series to double precision). */
double diag_kolmogorov_q(double lambda);

/* ---- autoregressive fit (diag_stats.c) -------------------------------------------------
 * x_t - mean = sum_{i=1..p} phi_i (x_{t-i} - mean) + a_t, by conditional least squares
 * (OLS of x_t on 1, x_{t-1}, ..., x_{t-p}) over the t where x_t and its p lags are valid.
 * The order minimises BIC = N log(RSS / N) + (p + 1) log N for p = 0..p_max, every order
 * fitted on the same rows (those valid for p_max); the chosen order is then refitted on all
 * rows valid for it. */
#define DIAG_AR_MAX 8
typedef struct diag_ar {
  int p;                   /* chosen order */
  double phi[DIAG_AR_MAX]; /* phi_1..phi_p */
  double phi_sum_var;      /* variance of sum phi_i (OLS covariance of the refit) */
  double mean;             /* c / (1 - sum phi); NaN when sum phi == 1 */
  double sigma2;           /* innovation variance RSS / (N - p - 1) */
  hb_int n_used;           /* rows of the refit */
} diag_ar;

/* p_max in 0..DIAG_AR_MAX; needs >= p_max + 10 rows valid for p_max. */
int diag_ar_fit(const double *x, hb_int n, int p_max, diag_ar *ar, hb_error *err);

/* ---- regression with autocorrelation-robust p-values (diag_stats.c) --------------------
 * y_t = b_0 + sum_j b_j x_tj + u_t. THE INTERCEPT IS ADDED HERE: x holds only the k
 * regressors (row-major, n rows by k columns, k may be 0 and x NULL), coef[0] is b_0 and
 * coef[j] (j = 1..k) the coefficient of column j - 1. Rows where y or any x is not finite
 * are left out. Method (feasible GLS, Cochrane & Orcutt 1949, then HAC):
 *  1. OLS on the valid rows, residuals u_t;
 *  2. diag_ar_fit on u_t (order by BIC up to ar_max);
 *  3. prewhitening y~_t = y_t - sum phi_i y_{t-i}, the same for every x column, the intercept
 *     column becoming 1 - sum phi_i, on the rows whose p lags are valid rows too (the first
 *     rows of every gap-free run are dropped, not filled);
 *  4. OLS of y~ on X~: coef, residuals e_t;
 *  5. Newey-West (1987) covariance (X~'X~)^-1 S (X~'X~)^-1 N / (N - k - 1) of the scores
 *     X~_t e_t with the Bartlett kernel, bandwidth by Andrews' (1991) AR(1) plug-in on the
 *     scores (the intercept's score left out of the plug-in when k > 0) unless given: what
 *     the AR filter left of the autocorrelation;
 *  6. t = coef / se, two-sided p from a t distribution with, per coefficient, df = the
 *     smaller of N - k - 1 - p and the Satterthwaite dof of its HAC variance (a quadratic
 *     form in e: (sum a_t^2)^2 / sum_{t,s} w_|t-s|^2 a_t^2 a_s^2, a_t the row's influence
 *     on the coefficient). A regressor that moves at a few instants only (a regime
 *     indicator switching a dozen times) gets about that many degrees of freedom instead
 *     of N: without this its p-values are too small. The intercept's dof also carries the
 *     uncertainty of 1 - sum phi (as in diag_summary_compute).
 * A perfect fit (step-1 RSS <= 1e-24 of the total sum of squares) skips the AR filter.
 * Least squares by QR (gsl_linalg) with unit-norm columns; a column dependent on the
 * others to 1e-9 relative is HB_ERR_NUMERIC. */
#define DIAG_REG_MAX 16 /* coefficients, intercept included */
typedef struct diag_regress_opts {
  int ar_max;       /* maximum AR order of the prewhitening filter (default 5; 0: OLS + HAC) */
  double bandwidth; /* Bartlett bandwidth in samples; <= 0: Andrews' plug-in (default) */
} diag_regress_opts;
void diag_regress_opts_default(diag_regress_opts *o);

typedef struct diag_regression {
  int n_coef;                /* k + 1 */
  double coef[DIAG_REG_MAX]; /* FGLS estimates, [0] intercept */
  double se[DIAG_REG_MAX];   /* HAC standard errors */
  double t[DIAG_REG_MAX];
  double p[DIAG_REG_MAX];        /* two-sided p-values */
  double df[DIAG_REG_MAX];       /* their t-distribution degrees of freedom */
  double coef_ols[DIAG_REG_MAX]; /* step 1 (for reference: consistent, not efficient) */
  hb_int n_valid;                /* rows with y and every x finite */
  hb_int n_used;                 /* prewhitened rows N */
  diag_ar ar;                    /* the prewhitening filter */
  double bandwidth;              /* Bartlett bandwidth used (lags < bandwidth) */
} diag_regression;

/* o may be NULL (defaults). Needs n_used > k + 1 + 2 and k + 1 <= DIAG_REG_MAX. */
int diag_regress(const double *y, const double *x, hb_int n, int k, const diag_regress_opts *o,
                 diag_regression *r, hb_error *err);

/* One coefficient of a regression with intercept, default options. */
typedef struct diag_test {
  double estimate;     /* FGLS estimate */
  double estimate_ols; /* OLS estimate (slope; for a regime the raw difference of means) */
  double se, t, df, p; /* as in diag_regression */
  hb_int n_used;
} diag_test;

/* y on x with intercept: the slope. */
int diag_slope_test(const double *y, const double *x, hb_int n, diag_test *t, hb_error *err);

/* Mean of y where mask[t] != 0 against the rest: y on the indicator of the mask (with
 * intercept), so the estimate is the FGLS shift and estimate_ols the raw difference of the
 * two means. Needs valid samples on both sides. */
int diag_regime_test(const double *y, const unsigned char *mask, hb_int n, diag_test *t,
                     hb_error *err);

/* ---- change points of the mean (diag_changepoint.c) ------------------------------------
 * The series is cut into blocks of `block` samples (60 = hourly for minute data), a block
 * with fewer than min_valid_frac * block valid samples is skipped, the others become their
 * mean b_j. On the kept b_j (m of them), PELT (Killick, Fearnhead & Eckley 2012) minimises
 *   sum over segments of sum (b_j - segment mean)^2 + (number of changes) * penalty,
 *   penalty = beta log(m) sigma2,
 * with segments of at least min_seg_blocks blocks (the pruning is delayed by that length so
 * it stays exact). sigma2 is the long-run variance of the block series, in two passes: pass
 * 1 a robust one, from the Gaussian-consistent MAD of the second differences
 * b_j - 2 b_{j-h} + b_{j-2h} at h = 1, 2 (variance gamma_0 (6 - 8 rho_h + 2 rho_2h), solved
 * for gamma_0 and an AR(1) rho, lrv = gamma_0 (1 + rho) / (1 - rho); neither a few shifts
 * nor a ramp move it); pass 2 the Andrews-Monahan long-run variance (diag_summary_compute)
 * of the block residuals about the segment means of pass 1; the segmentation under the
 * pass-2 sigma2 is the result. Each change is then refined to the sample: the split within
 * the kept block before the change and the block of the change that maximises
 * n1 n2 / (n1 + n2) (mean1 - mean2)^2 over the valid samples of the two segments.
 * Default beta = 3, measured on 10 days of minute AR(1) noise with hourly blocks, 1000
 * replicates per phi: a change reported in <= 0.3 % of null series for every phi in
 * {0, 0.5, 0.9, 0.95, 0.98, 0.99, 0.995, 0.998} (beta = 2.5: <= 1 %, beta = 2: <= 4.4 %,
 * beta = 1 (BIC): ~50 %); with phi = 0.95 (innovations 0.1, marginal sd 0.32, hourly means
 * sd 0.21) a +0.2 step is found in 93 %, a +0.5 step within 3 h of the truth in 96 %.
 * A ramp becomes a staircase whose first change lags the ramp's start by about half a step
 * width, (6 penalty / s^2)^(1/3) / 2 blocks for a slope s per block (2.4 h for 6 K/day in
 * that noise: 95 % of first changes within 6 h of the ramp's start; 1 K/day: ~8 h).
 * For the largest change in mean (|difference of adjacent segment means|): a regime test
 * (diag_regime_test: FGLS + HAC) on the samples of its two segments, after vs before. This
 * p-value is conditional on the location, which was chosen to make the shift large: it is
 * optimistic for a marginal change; diag_cp_cusum's p accounts for the search. */
typedef struct diag_cp_opts {
  hb_int block;          /* samples per block (default 60) */
  double min_valid_frac; /* keep a block with >= this fraction of valid samples (0.5) */
  double beta;           /* penalty factor (default 3) */
  hb_int min_seg_blocks; /* shortest segment in blocks (default 3) */
} diag_cp_opts;
void diag_cp_opts_default(diag_cp_opts *o);

typedef struct diag_changepoints {
  hb_int n_cp;         /* number of changes */
  hb_int *pos;         /* [n_cp] sample index of the first sample of each new segment */
  double *seg_mean;    /* [n_cp + 1] mean of the valid samples of each segment */
  hb_int n_blocks;     /* blocks kept (m) */
  double sigma2_block; /* long-run variance of the block series (pass 2) */
  double penalty;      /* beta log(m) sigma2_block */
  hb_int largest;      /* index into pos of the largest shift, -1 when n_cp == 0 */
  diag_test shift;     /* regime test of the largest shift (estimate: after - before) */
} diag_changepoints;

/* o may be NULL (defaults). Needs >= 2 min_seg_blocks kept blocks for a change to be
 * possible (fewer: no change, not an error) and >= 1 kept block. *cp is allocated here and
 * freed with diag_cp_destroy. */
int diag_cp_pelt(const double *y, hb_int n, const diag_cp_opts *o, diag_changepoints **cp,
                 hb_error *err);
void diag_cp_destroy(diag_changepoints **cp);

/* One change at most: the CUSUM of the kept block means (same blocks as PELT),
 * stat = max_k |sum_{j<k} (b_j - mean b)| / sqrt(m sigma2), sigma2 the Andrews-Monahan
 * long-run variance of the block residuals about the two means split at the argmax, and
 * p = diag_kolmogorov_q(stat) (sup of a Brownian bridge; Csorgo & Horvath 1997). pos = first
 * sample of the block after the argmax, shift = mean after - mean before (blocks). Measured
 * null rates at p < 0.05 (p < 0.01): 5.4 (1.5), 4.4 (1.0), 2.3 (0.4), 3.8 (1.8) % for
 * phi = 0, 0.95, 0.99, 0.998 (10 days of minutes, hourly blocks, 1000 replicates). */
typedef struct diag_cusum {
  hb_int pos;
  double shift, stat, p, sigma2_block;
  hb_int n_blocks;
} diag_cusum;
int diag_cp_cusum(const double *y, hb_int n, const diag_cp_opts *o, diag_cusum *c, hb_error *err);

/* ---- a train's recordings against its simulation (diag_compare.c) ----------------------
 * Residuals r_s(t) = recorded - simulated per sensor; per sensor its statistics (bias,
 * RMSE, whiteness), its mean by operating regime against the rest and its slope on each
 * operating regressor (one at a time, FGLS + HAC), its contrast with its peers; and the
 * mismatches: groups of sensors (scopes bearing .. train) whose residuals changed at an
 * onset, by a step or an effect growing with speed, found by a greedy search whose p-values
 * are Bonferroni-adjusted for the groups and signatures searched (diag_compare.c gives the
 * method). Regimes from the speed v and dv/dt (central difference): standstill v < 0.5 km/h,
 * run-up / braking |dv/dt| > 0.02 m/s^2, cruising by speed band, night 22-06 h (clock time
 * = time_s modulo a day). Regressors: speed (km/h), (speed / 100 km/h)^2, ambient (°C),
 * dv/dt (m/s^2), specific braking power max(0, -dv/dt) v (W/kg), time of day
 * cos(2 pi (h - 14) / 24), elapsed days. */
#include "fleet/fleet.h"

typedef enum {
  DIAG_SCOPE_BEARING = 0,
  DIAG_SCOPE_AXLE,
  DIAG_SCOPE_BOGIE,
  DIAG_SCOPE_CAR,
  DIAG_SCOPE_CAR_TYPE,
  DIAG_SCOPE_SIDE,
  DIAG_SCOPE_TRAIN,
  DIAG_NSCOPE
} diag_scope;
enum { DIAG_NREGIME = 9, DIAG_NREGRESSOR = 7, DIAG_NPEER = 5, DIAG_MAX_MISMATCH = 8 };
#define DIAG_MISMATCH_MAX_SENSORS 64
const char *diag_scope_name(diag_scope s); /* "bearing", ..., "train" */
const char *diag_regime_name(int i);       /* "standstill", "run-up", ... */
const char *diag_regressor_name(int i);    /* "speed_kmh", ... */
const char *diag_peer_name(int i);         /* "axle partner", "bogie", "car", ... */

typedef struct diag_compare_opts {
  double alpha;            /* significance of a mismatch, after adjustment (0.01) */
  double min_magnitude_k;  /* smallest fitted effect reported (0.25 K: above the sensor's
                              0.1 K quantum and the ROM's error, below any effect a bearing
                              engineer acts on) */
  hb_int min_post_samples; /* shortest effect and shortest run before it (180 = 3 h) */
  int max_mismatches;      /* at most DIAG_MAX_MISMATCH */
} diag_compare_opts;
void diag_compare_opts_default(diag_compare_opts *o);

typedef struct diag_sensor_report {
  diag_summary all, held; /* every sample; the held-out part (ok_held) */
  diag_whiteness ljung_box, cumper; /* Ljung-Box with 60 lags; cumulated periodogram */
  int ok_all, ok_held, ok_lb, ok_cp;
  diag_test regime[DIAG_NREGIME]; /* mean in the regime minus the rest */
  int regime_ok[DIAG_NREGIME];
  diag_test regressor[DIAG_NREGRESSOR]; /* slope, K per unit of the regressor */
  int regressor_ok[DIAG_NREGRESSOR];
  /* mean of r_s minus its peers' mean, bias-test p, number of peers (0: no such peer) */
  double peer_diff_k[DIAG_NPEER], peer_p[DIAG_NPEER];
  int peer_n[DIAG_NPEER];
} diag_sensor_report;

typedef struct diag_mismatch {
  diag_scope scope;
  char group[48]; /* "T01:2:1", "T01:2", "T01 bogie 1", "T01", "trailer cars", ... */
  char same_as[160]; /* other scopes with exactly these sensors ("car_type trailer cars"):
                        a group is reported at its most local scope */
  int n_sensors;
  int sensor[DIAG_MISMATCH_MAX_SENSORS]; /* recording sensor indices */
  char signature[16];                    /* "step", "speed", "speed_sq" */
  double effect_coef_k; /* K per unit of the signature (1; speed / 300 km/h; its square) */
  double magnitude_k;   /* the largest fitted effect after the onset */
  double start_s, start_min_s, start_max_s, end_s;
  char regime[32]; /* where the mean residual after the onset is largest, or "all" */
  double p_value;  /* Bonferroni-adjusted, conditional on the onset */
  double p_raw, score, evidence; /* evidence = -log10 p_raw, the ranking */
  int n_corr;                    /* regressors the residual moves with (p < alpha) */
  int corr[DIAG_NREGRESSOR];
  double corr_slope[DIAG_NREGRESSOR], corr_p[DIAG_NREGRESSOR];
} diag_mismatch;

typedef struct diag_compare_input {
  const fleet_rec *rec;          /* recorded temperatures, sensors, times */
  const double *const *sim_k;    /* per sensor, the simulation at every sample (NaN: none) */
  const double *speed_m_s;       /* as simulated (gaps bridged) */
  const double *ambient_k;
  long n_train;                  /* samples 0..n_train-1 were fitted */
} diag_compare_input;

typedef struct diag_compare diag_compare;
int diag_compare_run(const diag_compare_input *in, const diag_compare_opts *o,
                     diag_compare **out, hb_error *err);
void diag_compare_destroy(diag_compare **c);
int diag_compare_num_mismatches(const diag_compare *c);
const diag_mismatch *diag_compare_mismatch(const diag_compare *c, int i); /* by evidence */
const diag_sensor_report *diag_compare_sensor(const diag_compare *c, int sensor);
const double *diag_compare_residual_k(const diag_compare *c, int sensor);
const unsigned char *diag_compare_regime_mask(const diag_compare *c, int regime);
long diag_compare_num_tests(const diag_compare *c); /* (group, signature) pairs searched */
int diag_compare_num_groups(const diag_compare *c);

/* ---- candidate mechanisms (diag_mech.c) ---------------------------------------------------
 * Physics the base model leaves out, each with an identifier, a description, the scopes it
 * can act on, its parameters (unit, bounds, a typical value), whether it can start mid-record
 * and its route into the simulation (fleet_perturb). implemented = 0: described, its route
 * not built yet (planting or fitting it fails with a message). */
#define DIAG_MECH_MAX_PARAMS 3
typedef struct diag_mech_param {
  const char *key, *unit, *meaning;
  double lo, hi, def;
} diag_mech_param;
typedef struct diag_mech {
  const char *id, *description;
  unsigned scopes; /* bits 1 << diag_scope */
  int n_param;
  diag_mech_param param[DIAG_MECH_MAX_PARAMS];
  int onset;
  const char *route;
  int implemented;
} diag_mech;
int diag_mech_count(void);
const diag_mech *diag_mech_get(int i);
const diag_mech *diag_mech_find(const char *id); /* NULL: unknown */

/* An effect: a mechanism on a target with its parameters (in the mechanism's order) and
 * onset. Written ID:at=TARGET[,key=value...][,onset_day=D], TARGET a bearing (T01:2:1), an
 * axle (T01:2), a bogie (T01:bogie1: wheelsets 1-2), a car (T01), a car type (motor,
 * trailer), a side (bearing1, bearing2) or train; parameters not given take their typical
 * value. Errors name the spec, the key, the bounds or the scopes allowed. */
typedef struct diag_effect {
  const diag_mech *mech;
  diag_scope scope;
  char car[FLEET_CAR_MAX];
  int wheelset, bearing, bogie;
  fleet_car_type type;
  double value[DIAG_MECH_MAX_PARAMS];
  double onset_s; /* from time_s 0 */
} diag_effect;
int diag_effect_parse(const char *spec, diag_effect *e, hb_error *err);
int diag_effect_applies(const diag_effect *e, const fleet_sensor *s);
#define DIAG_MAX_EFFECTS 8
typedef struct diag_effect_list {
  int n;
  diag_effect e[DIAG_MAX_EFFECTS];
} diag_effect_list;
/* Effects separated by ';'. */
int diag_effect_list_parse(const char *specs, diag_effect_list *l, hb_error *err);
/* HB_ERR_VALUE naming the first effect whose route is not built, or that applies to none of
 * the n sensors. */
int diag_effect_list_check(const diag_effect_list *l, int n, const fleet_sensor *s,
                           hb_error *err);
/* The perturbation of sensor s by the effects that apply to it (diag_mech.c gives each
 * mechanism's), series over t_s (n) in buf; HB_ERR_VALUE for one not implemented. */
int diag_effects_perturb(const diag_effect *e, int ne, const fleet_perturb_in *in,
                         fleet_perturb_buf *buf, fleet_perturb *p, hb_error *err);
/* The same as a fleet_perturb_fn, user a diag_effect_list. */
int diag_effects_perturb_cb(void *user, const fleet_perturb_in *in, fleet_perturb_buf *buf,
                            fleet_perturb *p, hb_error *err);

/* wheel_flat: the flat length (mm) whose impacts make q_w of extra heat per bearing at
 * 300 km/h in hotbox's own chain (dynamics, SKF friction and bearing damping: the flat-length
 * study, results/validation/studies.md §1), NaN beyond the largest flat studied (60 mm), whose
 * heat diag_flat_max_heat_w gives: more than that is more than impacts can make. */
double diag_flat_length_mm(double q_w);
double diag_flat_max_heat_w(void);

/* How concealed an effect is (issue 12's proof: no one sees it by eye), from a recording
 * without it and the same recording with it (same seed: their difference is the effect):
 * per sensor the effect's peak max |with - without|, the sensor's day-to-day spread (the
 * standard deviation of its daily maxima, days with a sample, without the effect) and the
 * motor-trailer difference |mean of the motor sensors - mean of the trailer sensors| over
 * the samples (0 with one type). Concealed when on every sensor the effect touches its peak
 * is below its spread and (with both types) below the type difference. Reported: the sensor
 * with the largest peak / spread ratio. Our definitions: the issue gives none. */
typedef struct diag_concealment {
  int sensor; /* worst, -1 when the effect touches no sensor */
  double peak_k, spread_k, type_gap_k;
  int touched, concealed;
} diag_concealment;
int diag_concealment_of(const fleet_rec *without, const fleet_rec *with, diag_concealment *c,
                        hb_error *err);

/* hotbox compare's outputs: DIR/compare.json (the calibration with standard errors and
 * correlation matrices, every sensor's statistics, the mismatches ranked by evidence, the
 * timings), DIR/report.md and its PNGs (recorded against simulated for the worst sensors,
 * the residual by regime of the worst one, the peer map: cars x positions coloured by the
 * held-out mean residual). Every file is written atomically. */
#define DIAG_REPORT_NTIMES 8
typedef struct diag_compare_result {
  const char *case_path, *rec_path;
  const fleet_rec *rec;
  const fleet_calib *calib;
  const diag_compare *cmp;
  const double *speed_m_s; /* as simulated */
  const char *rom_path;
  int rom_dim, rom_from_cache;
  /* the sensor model (fleet_train_sensor_model): used, its difference from the ROM over the
   * first day at the start and at the fitted calibration (K), the tolerance ([train]
   * rom_tol_k), its build or load time; the simulations: count, seconds, simulated days */
  int sensor_model;
  double sensor_gap_start_k, sensor_gap_fitted_k, sensor_tol_k, sensor_build_s;
  long sims;
  double sim_s, sim_days;
  const char *time_name[DIAG_REPORT_NTIMES]; /* NULL: unused slot */
  double time_s[DIAG_REPORT_NTIMES];
} diag_compare_result;
int diag_compare_write(const char *dir, const diag_compare_result *res, hb_error *err);

/* ---- naming the physics left out (diag_fit.c, hotbox diagnose) -----------------------------
 * Forward selection of candidate mechanisms for the mismatches diag_compare_run locates; the
 * method and the four acceptance tests are at the head of diag_fit.c. */
typedef struct diag_fit_opts {
  double dbic_max;       /* accept at ΔBIC <= this (-10) */
  double held_gain_min;  /* held-out RMSE of the affected sensors lower by this share (0.2) */
  double held_block_s;   /* ... the RMSE of the residual's means over blocks this long (3600 s;
                            0: of the samples themselves; diag_fit.c) */
  double se_rel_max;     /* a parameter's standard error below this share of its value (0.5) */
  double corr_max;       /* no correlation above this with another parameter (0.95) */
  double onset_se_max_s; /* an onset's standard error below this (1 day) */
  double whiteness_tol;  /* Ljung-Box Q at most this share above the model without (0.05) */
  int max_steps;         /* effects accepted at most (4, <= DIAG_MAX_EFFECTS) */
  int max_mismatches;    /* mismatches examined per step, by evidence (2) */
  int max_fits;          /* candidates fitted per mismatch, by rank (3) */
  double peer_reference_k; /* a car type's common-mode misfit (RMS, K) above which its sensors
                              are referenced to their peers (1 K; diag_fit.c) */
  int threads; /* candidates ranked and fitted side by side: 1 or 2 (0: 2 when the machine
                  has 2 cores or more); the train gets a second worker for it, and the result
                  does not depend on it */
  diag_compare_opts compare;
  FILE *log; /* progress, NULL: quiet */
} diag_fit_opts;
void diag_fit_opts_default(diag_fit_opts *o);

typedef struct diag_candidate {
  diag_effect effect;  /* the mechanism at its target; the fitted values and onset */
  char target[48];     /* as in at= ("T01:2") */
  int step, mismatch;  /* forward step and the rank of the mismatch it was tried for (0..) */
  int n_sensors;       /* the sensors it is fitted on: the first n_target it acts on, the */
  int n_target;        /* rest its car type's other sensors (type_film_factor) */
  int sensor[DIAG_MISMATCH_MAX_SENSORS];
  double type_film_factor, type_film_factor_se; /* airflow_shielding on part of a car type:
                          the type's installation factor refitted with it, as a factor on the
                          calibration's (the film_factor is then relative to the rest of the
                          type); NaN otherwise */
  double score;        /* ranking: share of those sensors' training residual explained */
  int fitted, iterations;
  double se[DIAG_MECH_MAX_PARAMS]; /* standard errors of the values */
  double onset_se_s;               /* NaN: no onset fitted */
  double max_corr;                 /* largest |correlation| of a mechanism parameter */
  char max_corr_with[48];          /* with which parameter */
  double max_corr_tested;          /* the largest with a parameter without a prior (the
                                      effect's own, a joint type factor): the one tested
                                      against corr_max. A sensor's friction factor and
                                      offset are random effects with the calibration's
                                      priors; the standard errors include the trade-off
                                      with them, so a correlation with one is reported */
  int at_bound;
  double delta_bic, n_eff;
  long n_obs; /* training samples of the affected sensors */
  double rmse_train_before_k, rmse_train_after_k;
  double rmse_held_before_k, rmse_held_after_k; /* the held-out test's: of block means */
  double rmse_held_sample_before_k, rmse_held_sample_after_k; /* the same samples, unaveraged */
  double lb_before, lb_after; /* Ljung-Box Q summed over the affected sensors (training) */
  double flat_mm;             /* wheel_flat: the flat length implied (NaN: beyond the study) */
  int accepted;
  char failed[200]; /* the first test it failed ("" when accepted) */
  diag_effect start; /* the values and onset the fit started from (the ranking's) */
  int same_as_step;  /* -1, or the earlier step whose identical fit this repeats (the same
                        start on sensors whose simulations have not changed since) */
} diag_candidate;

typedef struct diag_diagnosis diag_diagnosis;
/* On t's recording with the calibration cal (fleet_calibrate on t, which leaves the type
 * calibrations at the estimates). t is used (simulations) and must outlive the result. */
int diag_diagnose(fleet_train *t, const fleet_calib *cal, const diag_fit_opts *o,
                  diag_diagnosis **out, hb_error *err);
void diag_diagnosis_destroy(diag_diagnosis **d);
int diag_diagnosis_num_effects(const diag_diagnosis *d); /* accepted, in order */
const diag_candidate *diag_diagnosis_effect(const diag_diagnosis *d, int i);
int diag_diagnosis_num_tried(const diag_diagnosis *d); /* every candidate ranked */
const diag_candidate *diag_diagnosis_tried(const diag_diagnosis *d, int i);
/* The located mismatches before any effect (final 0) and after the accepted ones (1). */
const diag_compare *diag_diagnosis_compare(const diag_diagnosis *d, int final);
/* A sensor's simulation before (final 0: the calibration's) and with the accepted effects. */
const double *diag_diagnosis_sim_k(const diag_diagnosis *d, int sensor, int final);
long diag_diagnosis_num_train(const diag_diagnosis *d);
/* The block the held-out RMSE averages over (diag_fit_opts.held_block_s; 0: the samples). */
double diag_diagnosis_held_block_s(const diag_diagnosis *d);
/* Whether type ty's sensors were referenced to their peers; the RMS of its common-mode misfit
 * over the training part into *rms_k (may be NULL). */
int diag_diagnosis_peer_reference(const diag_diagnosis *d, fleet_car_type ty, double *rms_k);
void diag_diagnosis_sim_stats(const diag_diagnosis *d, long *sims, double *seconds);

/* hotbox diagnose's outputs: DIR/diagnosis.json, DIR/report.md, DIR/report.html (one file,
 * its plots embedded) and the PNGs, each written atomically. */
typedef struct diag_diagnosis_result {
  const char *case_path, *rec_path;
  const fleet_rec *rec;
  const fleet_calib *calib;
  const diag_diagnosis *diag;
  const double *speed_m_s;
  double time_s[4]; /* read + model, calibration, diagnosis, total */
  double rom_s;     /* the ROM's build or load */
} diag_diagnosis_result;
int diag_diagnosis_write(const char *dir, const diag_diagnosis_result *res, hb_error *err);

#endif
