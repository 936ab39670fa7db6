/* hotbox — command-line front end: parse arguments, call the modules, print.
 * Sources: docs/references.md. */
#include <assimp/version.h>
#include <cholmod.h>
#include <ida/ida.h>
#include <sundials/sundials_config.h>
#include <gsl/gsl_version.h>
#include <limits.h>
#include <stddef.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "case/case.h"
#include "core/core.h"
#include "diagnose/diagnose.h"
#include "dynamics/dynamics.h"
#include "fem/fem.h"
#include "fleet/fleet.h"
#include "mesh/mesh.h"
#include "report/report.h"
#include "run/run.h"
#include "study/study.h"

/* OpenBLAS' own introspection (declared here: Debian ships no header for it). */
char *openblas_get_config(void);
int openblas_get_num_threads(void);

#define MAX_SETS 256

/* LeakSanitizer builds: fontconfig (under PLplot's cairo driver) keeps its font cache for
 * the life of the process by design; it does not grow per plot (tests/test_report_plot.c). */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:libfontconfig.so\n"; }

typedef struct cli {
  const char *command;
  const char *positional;
  const char *out;
  const char *sets[MAX_SETS];
  int nset;
  int quiet;
  const char *ccx_solver;
  const char *block, *size, *in, *vtu, *bonded, *params, *level;
  const char *profile;
  int resume;
  int band;
  int vibration; /* dynamics --vibration */
  const char *vary[STUDY_MAX_KEYS + 1];
  int nvary;
  int force;
  long jobs, max_fits; /* OPT_WHOLE fields are long */
  const char *compare, *recordings, *train, *effect, *truth, *train_days;
  int rebuild;
  long days, seed;
} cli;

static const char USAGE[] =
    "hotbox " HOTBOX_VERSION " — temperatures of railway axle-box bearings by 3-D finite elements\n"
    "\n"
    "usage: hotbox <command> [options]\n"
    "       hotbox --version | --help | <command> --help\n"
    "\n"
    "commands:\n"
    "  solve CASE        steady temperature field of a case; writes nodes.csv, field.vtu,\n"
    "                    summary.json\n"
    "  export-ccx CASE   the same problem as a CalculiX input deck (DC3D8, *FILM, *DFLUX,\n"
    "                    *RADIATE) for cross-checks\n"
    "  dynamics CASE     3-D vehicle-track-bearing dynamics of a case (trailer car on\n"
    "                    slab track); writes loads.csv, summary.json\n"
    "  run CASE          steady coupled run (dynamics -> SKF friction -> FE), --band\n"
    "  transient CASE    coupled run over an operating profile (--profile CSV)\n"
    "  study CASE        a sweep of runs over --vary KEY=SPEC grids, in parallel, resumable\n"
    "  synth CASE        a synthetic train recording from the case's reduced-order model\n"
    "  compare CASE      a train's recordings against the case: every sensor simulated,\n"
    "                    calibrated, the residuals analysed, mismatches located\n"
    "  diagnose CASE     what physics the model left out: candidate mechanisms fitted to the\n"
    "                    located mismatches, accepted on four tests, the fit shown improving\n"
    "  rom CASE          the case's reduced-order model (built once, stored) over a profile,\n"
    "                    against a full transient's history with --compare\n"
    "  mesh              generate the axle-box bearing mesh (or a block), or import a mesh;\n"
    "                    report its parts and quality, write it as OBJ (import convention),\n"
    "                    its observation nodes as CSV, and/or VTU\n"
    "\n"
    "Case files, mesh convention and outputs: README.md and mesh/README.md.\n";

static const char USAGE_SOLVE[] =
    "usage: hotbox solve CASE [--set section.key=value ...] [--out DIR] [--quiet]\n"
    "\n"
    "Steady solve of CASE (INI). Writes, each atomically:\n"
    "  DIR/nodes.csv     name,part,x_m,y_m,z_m,temp_c at the case's probes\n"
    "  DIR/field.vtu     temperature_c (point data), part and heat_flux_w_m2 (cell data)\n"
    "  DIR/summary.json  iterations, energy balance, per-part min/mean/max, timings\n"
    "options:\n"
    "  --set S.K=V   override key K of section [S] (no dot: [case]); repeatable\n"
    "  --out DIR     output directory (default: [case] output, else results/<name>)\n"
    "  --quiet       print only warnings and errors\n"
    "exit status: 0 converged, 1 error, 2 usage, 3 not converged (results still written)\n";

static const char USAGE_RUN[] =
    "usage: hotbox run CASE [--set section.key=value ...] [--band] [--out DIR] [--quiet]\n"
    "\n"
    "Steady coupled run: bearing loads from the dynamics model at [run] speed_kmh (cached in\n"
    "[heat] cache_dir), the SKF friction moment per row (base-oil viscosity at [friction]\n"
    "viscosity_at), its power and the bearing damping's on the bearing's faces, the contact\n"
    "conductance of every roller, films (seed 003 inside, standard correlations outside) and\n"
    "radiation, the FE steady solve; repeated until the contact and cavity temperatures\n"
    "settle to [heat] tol_k. Writes, each atomically:\n"
    "  DIR/nodes.csv       the observation nodes, temp_c (--band: temp_low_c, temp_c,\n"
    "                      temp_high_c)\n"
    "  DIR/field.vtu       temperature_c, heat_flux_w_m2, friction_flux_w_m2, part\n"
    "  DIR/summary.json    power per row and mechanism, viscosity, films, per-part\n"
    "                      min/mean/max, energy balance, timings\n"
    "  DIR/plots/components.png, DIR/plots/section.png\n"
    "options:\n"
    "  --set S.K=V   override key K of section [S]; shorthands: speed_kmh=V (run.),\n"
    "                ambient_c=T (heat.), flat.length_mm=L (the observed wheel's flat)\n"
    "  --band        also the low and high friction of the uncertainty band (README\n"
    "                \"Uncertainty band\"), each from the nominal field: about 2x one run\n"
    "  --out DIR     output directory (default: [case] output, else results/<name>)\n"
    "  --quiet       print only warnings and errors\n"
    "exit status: 0 done, 1 error, 2 usage, 130 interrupted\n";

static const char USAGE_TRANSIENT[] =
    "usage: hotbox transient CASE --profile CSV [--set section.key=value ...] [--out DIR]\n"
    "                        [--resume] [--quiet]\n"
    "\n"
    "Transient coupled run over an operating profile (CSV time_s,speed_kmh,ambient_c; e.g.\n"
    "loads/profiles/service_day.csv) from a cold start at its first ambient temperature.\n"
    "Bearing loads come from a table of dynamics runs at [transient] speeds_kmh (cached),\n"
    "interpolated in speed; friction, viscosity and films follow the field continuously.\n"
    "Writes DIR/history.csv (a row every history_every_s: time, speed, ambient, every\n"
    "observation node in °C, cavity, friction power), DIR/field_<t>s.vtu and\n"
    "DIR/checkpoint.bin every snapshot_every_s, DIR/summary.json, DIR/plots/history.png.\n"
    "options:\n"
    "  --profile CSV  the operating profile (required)\n"
    "  --resume       continue from DIR/checkpoint.bin (same case and profile)\n"
    "  --force        run a profile longer than 366 days or snapshots above 20 GB\n"
    "  --set, --out, --quiet as for run\n"
    "Ctrl-C stops at the next history row and keeps everything written up to it (exit 130).\n";

static const char USAGE_ROM[] =
    "usage: hotbox rom CASE --profile CSV [--compare HISTORY.csv] [--rebuild]\n"
    "                  [--set section.key=value ...] [--out DIR] [--quiet]\n"
    "\n"
    "The case's reduced-order model of its coupled transient (README \"Reduced-order model\"):\n"
    "built from the FE matrices at the case's steady field (moment matching, POD, size by an\n"
    "error estimate) and stored in [heat] cache_dir, or loaded from there; then run over the\n"
    "profile at 1-minute steps from a cold start. Writes DIR/history.csv (as transient's\n"
    "without cavity_c) and DIR/summary.json (basis size, error estimate against size,\n"
    "timings). Default DIR: results/<case>/rom.\n"
    "options:\n"
    "  --profile CSV        the operating profile (required)\n"
    "  --compare HISTORY    a transient's history.csv of the same case and profile: the\n"
    "                       largest |ROM - full| per observation node goes to summary.json\n"
    "  --rebuild            build the model anew even when a stored one matches\n";

static const char USAGE_SYNTH[] =
    "usage: hotbox synth CASE --days N [--seed S] [--train M01:motor,T02:trailer[:W],...]\n"
    "                    [--profile CSV] [--set section.key=value ...] --out REC.csv [--quiet]\n"
    "\n"
    "A synthetic recording (the format hotbox reads, README \"Train and recordings\") of a\n"
    "train in service, every sensor simulated through the case's reduced-order model (built\n"
    "once and stored in [heat] cache_dir): N days of service varied from the service-day\n"
    "profile ([train] service_day, or --profile) by seed S, an ambient with a diurnal cycle and\n"
    "a weather drift about [heat] ambient_c, each bearing's own friction factor and mounting\n"
    "offset, sensor noise, 0.1 K quantisation and dropouts; the truth in the header's meta\n"
    "lines (truth_friction_mult, truth_offset_k, truth_calibration). One sample a minute.\n"
    "options:\n"
    "  --days N      whole days, 1..3650 (required)\n"
    "  --seed S      random seed, a whole number >= 0 (default 0)\n"
    "  --train LIST  cars as <car>:motor or <car>:trailer, optionally :<wheelsets 1..8>\n"
    "                (default M01:motor,T01:trailer, 4 wheelsets: 16 sensors <car>:<ws>:<b>)\n"
    "  --profile CSV the service day to vary (default: the case's [train] service_day)\n"
    "  --out REC.csv the recording, written atomically (required)\n"
    "  --truth LIST  the car types' calibration to simulate with, as\n"
    "                <type>:<installation factor>:<friction scale>,... (default: the case's)\n"
    "  --effect SPEC planted effects, ';'-separated: ID:at=TARGET[,key=value...][,onset_day=D]\n"
    "                (README \"Candidate mechanisms\"; the truth_effects meta line)\n"
    "  --set, --quiet as for run\n";

static const char USAGE_COMPARE[] =
    "usage: hotbox compare CASE --recordings REC.csv [--train-days D] [--out DIR]\n"
    "                      [--set section.key=value ...] [--quiet]\n"
    "\n"
    "A train's recorded axle-box temperatures (README \"Train and recordings\") against the\n"
    "case: every sensor simulated from the recording's own speed and ambient through the\n"
    "case's reduced-order model (built once, stored in [heat] cache_dir); per car type the\n"
    "outside films' installation factor and the friction scale fitted on the first D days\n"
    "(each bearing's friction factor and sensor offset as random effects), the rest held out;\n"
    "the residuals analysed per sensor (bias, RMSE, whiteness, regimes, regressors, peers) and\n"
    "the mismatches located in the train (bearing .. train) and in time (README \"Compare\").\n"
    "Writes, each atomically: DIR/compare.json, DIR/report.md and its PNG plots.\n"
    "options:\n"
    "  --recordings REC.csv  the recording (required)\n"
    "  --train-days D        days fitted from the start (default: half the record, 1 to 7)\n"
    "  --out DIR             default <[case] output, else results/<case>>/compare\n"
    "  --set, --quiet        as for run\n"
    "exit status: 0 no mismatch, 4 mismatches found (results written), 1 error, 2 usage\n";

static const char USAGE_DIAGNOSE[] =
    "usage: hotbox diagnose CASE --recordings REC.csv [--train-days D] [--max-fits N]\n"
    "                       [--out DIR] [--set section.key=value ...] [--quiet]\n"
    "\n"
    "What physics the model left out: compare's calibration and located mismatches, then for\n"
    "each mismatch the candidate mechanisms (README \"Candidate mechanisms\") whose scope\n"
    "covers it, ranked by how much of the residual each explains, the best fitted by\n"
    "non-linear least squares with the affected bearings' own parameters, and accepted only\n"
    "on four tests (ΔBIC <= -10 at the effective sample size, held-out RMSE down >= 20 %,\n"
    "identifiable parameters, residual whiteness no worse); repeated on the new residuals\n"
    "until nothing is accepted (README \"Diagnose\"). Writes, each atomically:\n"
    "DIR/diagnosis.json, DIR/report.md, DIR/report.html (self-contained) and the PNG plots.\n"
    "options:\n"
    "  --recordings REC.csv  the recording (required)\n"
    "  --train-days D        days fitted from the start (default: half the record, 1 to 7)\n"
    "  --max-fits N          candidates fitted per mismatch, by rank (default 3, 1 to 64):\n"
    "                        more shows how the lower-ranked ones fare, at a few s each\n"
    "  --out DIR             default <[case] output, else results/<case>>/diagnose\n"
    "  --set, --quiet        as for run\n"
    "exit status: 0 adequate, 4 missing physics named (results written), 1 error, 2 usage\n";

static const char USAGE_CCX[] =
    "usage: hotbox export-ccx CASE [--set section.key=value ...] --out DIR\n"
    "                        [--solver spooles|iterative-cholesky]\n"
    "\n"
    "Writes DIR/<name>.inp, a CalculiX 2.20 heat-transfer deck of the same steady problem\n"
    "(kelvin, absolute zero 0). Run it with: cd DIR && ccx -i <name>\n"
    "  --solver  CalculiX equation solver written into *HEAT TRANSFER (default spooles)\n";

static const char USAGE_MESH[] =
    "usage: hotbox mesh [--params FILE.ini] [--level coarse|medium|fine]\n"
    "                   [--set section.key=value ...] [--out FILE.obj] [--vtu FILE.vtu]\n"
    "       hotbox mesh (--block NX,NY,NZ --size LX,LY,LZ [--force] | --in FILE [--bonded all])\n"
    "                   [--out FILE.obj] [--vtu FILE.vtu]\n"
    "\n"
    "Without --block or --in, generates the axle-box bearing (double-row tapered roller\n"
    "bearing, cage, seals, hollow axle, housing with seat, end cover) from the parameters\n"
    "of FILE.ini (default: the built-in values, the same as mesh/abb.ini), at --level\n"
    "(default medium; about 40k, 150k, 500k cells), and writes with --out the mesh plus\n"
    "FILE.probes.csv, the 36 observation nodes of seed 003 Table 2 (name,part,x_m,y_m,z_m,\n"
    "description). --block generates a structured block [0,LX]x[0,LY]x[0,LZ] m (part\n"
    "'block', surfaces xmin..zmax); --in imports FILE by its extension: .inp (CalculiX/\n"
    "Abaqus), .msh, .bdf/.nas, .unv (through Gmsh), else OBJ (mesh/README.md). Every mode prints\n"
    "parts, cell counts, volumes, quality and surface areas, and writes the mesh in the\n"
    "import convention (--out) and/or for ParaView (--vtu).\n"
    "  --params FILE  generator parameters ([abb], [coarse], [medium], [fine])\n"
    "  --level L      mesh density: coarse, medium (default) or fine\n"
    "  --set S.K=V    override key K of section [S] of the parameters (e.g. abb.box_wall_mm=30)\n"
    "  --bonded all   merge coincident nodes across parts on OBJ import (default: per part;\n"
    "                 .inp/.msh/.bdf/.unv nodes are taken as given)\n"
    "  --force        a --block of more than 20 million cells\n";

static const char USAGE_DYNAMICS[] =
    "usage: hotbox dynamics CASE [--set section.key=value ...] [--out DIR] [--rollers BOX]\n"
    "                            [--vibration] [--quiet]\n"
    "\n"
    "Simulates the 3-D vehicle-track-bearing model (a trailer car: car body, 2 bogies, 4\n"
    "wheelsets, 8 axle boxes with double-row TRBs roller by roller; two rails on fasteners and\n"
    "slab; Hertz contact, creep, irregularity, wheel flats and polygons) over [run]\n"
    "distance_m after run_in_m at speed_kmh, and writes, each atomically:\n"
    "  DIR/loads.csv     t_s,x_m, then per box/wheel k = 0..7 (k = 2 wheelset + side): row\n"
    "                    radial and axial forces, bearing resultant, max roller load,\n"
    "                    wheel-rail vertical and lateral force, box vertical acceleration\n"
    "                    at [run] output_hz (columns: README.md, ### Dynamics)\n"
    "  DIR/summary.json  per box and row mean/RMS/peak of radial and axial force, roller load\n"
    "                    by azimuth (36 bins), wheel-rail statistics, spectrum peaks of box\n"
    "                    acceleration and wheel-rail force, time step, wall time\n"
    "Case keys: README.md (### Dynamics), example cases/dynamics.ini.\n"
    "options:\n"
    "  --set S.K=V   override key K of section [S] (e.g. wheel:0.flat=rounded,\n"
    "                wheel:0.flat_length_mm=30, run.speed_kmh=200); repeatable\n"
    "  --out DIR     output directory (default: [case] output, else results/<name>)\n"
    "  --rollers BOX write DIR/rollers_BOX.csv, every roller's load at every time step\n"
    "                (BOX = 2 wheelset + side, 0..7; same as --set run.rollers_box=BOX)\n"
    "  --vibration   the axle-box acceleration of [run] vibration_box (default: [bearing]\n"
    "                fault_box) at every time step, its spectrum and its envelope spectrum\n"
    "                (band [run] vibration_band_lo_hz .. _hi_hz, Hilbert envelope):\n"
    "                DIR/vibration.csv, vibration_spectrum.csv, envelope_spectrum.csv,\n"
    "                vibration.json (fault-frequency peaks), vibration_accel.png,\n"
    "                vibration_spectrum.png, envelope_spectrum.png (README.md, ### Dynamics)\n"
    "  --quiet       no progress, no summary on stdout\n"
    "Ctrl-C stops the run and still writes both files up to that time (summary.json\n"
    "\"interrupted\": true).\n"
    "exit status: 0 done, 1 error, 2 usage, 130 interrupted (results written)\n";

static const char USAGE_STUDY[] =
    "usage: hotbox study CASE --vary KEY=SPEC [--vary ...] [--set section.key=value ...]\n"
    "                    [--band] [--profile CSV] [--jobs N] [--force] --out DIR [--quiet]\n"
    "\n"
    "Runs CASE at every point of the grid of the varied keys (several --vary: every\n"
    "combination): steady runs (as hotbox run; --band with the friction band), or with\n"
    "--profile a transient per case. KEY is any key --set accepts (shorthands speed_kmh,\n"
    "ambient_c); SPEC a list a,b,c or a range start:step:end (end included). The cases share\n"
    "one loaded case (mesh, FE pattern and symbolic analysis; a key of the mesh or the\n"
    "thermal sections loads it anew per value) and the dynamics cache; a steady case starts\n"
    "from the field of the finished case nearest in the varied keys. Writes:\n"
    "  DIR/study.csv      a row per case: the varied values, status, every named node in °C,\n"
    "                     per-part mean and max, friction and damping power per row,\n"
    "                     coupling iterations (transient: each node's maximum and end)\n"
    "  DIR/study.json     the spec, the hotbox version, each case's status and time\n"
    "  DIR/cases/<id>/    each case's outputs (as hotbox run or transient)\n"
    "  DIR/plots/KEY_GROUP.png  seed 003 Figs 12-13's node groups against each key\n"
    "Finished cases are never recomputed: after Ctrl-C, a kill or a crash the same command\n"
    "continues. A failed case is recorded with its error and the study goes on.\n"
    "options:\n"
    "  --vary KEY=SPEC  a varied key (up to 8)\n"
    "  --jobs N         N worker processes on this machine (default 1); under mpirun the\n"
    "                   ranks share the cases instead (built with -DHOTBOX_MPI=ON)\n"
    "  --force          allow more than 10000 cases\n"
    "  --set, --band, --profile, --out, --quiet as for run and transient\n"
    "exit status: 0 all cases done, 3 some cases failed, 1 error, 2 usage, 130 interrupted\n";

static int usage_error(const char *msg, const char *usage) {
  fprintf(stderr, "hotbox: %s\n\n%s", msg, usage);
  return 2;
}

static const char *usage_of(const char *cmd) {
  if (!cmd) return USAGE;
  if (!strcmp(cmd, "solve")) return USAGE_SOLVE;
  if (!strcmp(cmd, "export-ccx")) return USAGE_CCX;
  if (!strcmp(cmd, "mesh")) return USAGE_MESH;
  if (!strcmp(cmd, "dynamics")) return USAGE_DYNAMICS;
  if (!strcmp(cmd, "run")) return USAGE_RUN;
  if (!strcmp(cmd, "transient")) return USAGE_TRANSIENT;
  if (!strcmp(cmd, "rom")) return USAGE_ROM;
  if (!strcmp(cmd, "study")) return USAGE_STUDY;
  if (!strcmp(cmd, "synth")) return USAGE_SYNTH;
  if (!strcmp(cmd, "compare")) return USAGE_COMPARE;
  if (!strcmp(cmd, "diagnose")) return USAGE_DIAGNOSE;
  return NULL;
}

/* Parses argv after the command; returns 0, or the exit status to stop with. */
/* --set shorthands of the operating point: speed_kmh=V is run.speed_kmh, ambient_c=T is
 * heat.ambient_c (a key without a section would otherwise mean [case]). */
static const char *set_shorthand(const char *s, int k) {
  static char buf[MAX_SETS + STUDY_MAX_KEYS + 1][128];
  static const char *const keys[][2] = {{"speed_kmh", "run."}, {"ambient_c", "heat."}};
  const char *key = s + strspn(s, " \t"), *eq = strchr(key, '=');
  size_t n = eq ? (size_t)(eq - key) : 0;
  while (n && (key[n - 1] == ' ' || key[n - 1] == '\t')) n--; /* "speed_kmh = 300" */
  for (size_t i = 0; i < sizeof keys / sizeof *keys; i++)
    if (n == strlen(keys[i][0]) && !strncmp(key, keys[i][0], n)) {
      snprintf(buf[k], sizeof buf[k], "%s%s", keys[i][1], key);
      return buf[k];
    }
  return s;
}

/* v a whole number in [lo, hi] into *n: 1 when it is. */
static int parse_whole(const char *v, long lo, long hi, long *n) {
  char *end = NULL;
  *n = strtol(v, &end, 10);
  return !*end && end != v && *n >= lo && *n <= hi;
}

/* ---- options: one table says which command takes which option ---------------------- */

typedef enum {
  OPT_HELP,    /* prints the command's usage */
  OPT_FLAG,    /* int field = 1 */
  OPT_STRING,  /* const char * field = the next argument (non-empty) */
  OPT_SET,     /* appended to sets (shorthands expanded) */
  OPT_VARY,    /* appended to vary */
  OPT_ROLLERS, /* --rollers BOX: --set run.rollers_box=BOX */
  OPT_WHOLE    /* long field = the next argument, a whole number in [lo, hi] */
} opt_kind;

typedef struct opt_def {
  const char *name;
  const char *commands; /* " cmd cmd " that take it; NULL: every command */
  opt_kind kind;
  size_t field; /* offsetof(cli, ...) */
  long lo, hi;  /* OPT_WHOLE */
} opt_def;

#define F(f) offsetof(cli, f)
static const opt_def OPTIONS[] = {
    {"--help", NULL, OPT_HELP, 0, 0, 0},
    {"-h", NULL, OPT_HELP, 0, 0, 0},
    {"--quiet", NULL, OPT_FLAG, F(quiet), 0, 0},
    {"--set", NULL, OPT_SET, 0, 0, 0},
    {"--out", NULL, OPT_STRING, F(out), 0, 0},
    {"--solver", " export-ccx ", OPT_STRING, F(ccx_solver), 0, 0},
    {"--block", " mesh ", OPT_STRING, F(block), 0, 0},
    {"--size", " mesh ", OPT_STRING, F(size), 0, 0},
    {"--in", " mesh ", OPT_STRING, F(in), 0, 0},
    {"--vtu", " mesh ", OPT_STRING, F(vtu), 0, 0},
    {"--bonded", " mesh ", OPT_STRING, F(bonded), 0, 0},
    {"--params", " mesh ", OPT_STRING, F(params), 0, 0},
    {"--level", " mesh ", OPT_STRING, F(level), 0, 0},
    {"--force", " mesh transient study ", OPT_FLAG, F(force), 0, 0},
    {"--rollers", " dynamics ", OPT_ROLLERS, 0, 0, 0},
    {"--vibration", " dynamics ", OPT_FLAG, F(vibration), 0, 0},
    {"--band", " run study ", OPT_FLAG, F(band), 0, 0},
    {"--profile", " transient rom study synth ", OPT_STRING, F(profile), 0, 0},
    {"--resume", " transient ", OPT_FLAG, F(resume), 0, 0},
    {"--compare", " rom ", OPT_STRING, F(compare), 0, 0},
    {"--rebuild", " rom ", OPT_FLAG, F(rebuild), 0, 0},
    {"--vary", " study ", OPT_VARY, 0, 0, 0},
    {"--jobs", " study ", OPT_WHOLE, F(jobs), 1, 64},
    {"--days", " synth ", OPT_WHOLE, F(days), 1, FLEET_SYNTH_MAX_DAYS},
    {"--seed", " synth ", OPT_WHOLE, F(seed), 0, LONG_MAX},
    {"--train", " synth ", OPT_STRING, F(train), 0, 0},
    {"--effect", " synth ", OPT_STRING, F(effect), 0, 0},
    {"--truth", " synth ", OPT_STRING, F(truth), 0, 0},
    {"--recordings", " compare diagnose ", OPT_STRING, F(recordings), 0, 0},
    {"--train-days", " compare diagnose ", OPT_STRING, F(train_days), 0, 0},
    {"--max-fits", " diagnose ", OPT_WHOLE, F(max_fits), 1, 64},
};
#undef F

static const opt_def *find_option(const char *name) {
  for (size_t i = 0; i < sizeof OPTIONS / sizeof *OPTIONS; i++)
    if (!strcmp(OPTIONS[i].name, name)) return &OPTIONS[i];
  return NULL;
}

static int takes(const opt_def *o, const char *cmd) {
  char padded[64];
  snprintf(padded, sizeof padded, " %s ", cmd);
  return !o->commands || strstr(o->commands, padded) != NULL;
}

/* The option's value argv[*i + 1] (consumed), or NULL after a usage error in *status. */
static const char *option_value(int argc, char **argv, int *i, const char *usage, int *status) {
  if (*i + 1 >= argc || !argv[*i + 1][0]) {
    char msg[256];
    snprintf(msg, sizeof msg, "option %s needs a value%s", argv[*i], *i + 1 < argc ? " (got '')" : "");
    *status = usage_error(msg, usage);
    return NULL;
  }
  return argv[++*i];
}

static int whole_option(const opt_def *o, const char *v, cli *a, const char *usage) {
  long n;
  if (parse_whole(v, o->lo, o->hi, &n)) {
    *(long *)((char *)a + o->field) = n;
    return 0;
  }
  char msg[256];
  if (o->hi == LONG_MAX)
    snprintf(msg, sizeof msg, "%s: expected a whole number >= %ld, got '%.64s'", o->name, o->lo, v);
  else
    snprintf(msg, sizeof msg, "%s: expected a whole number from %ld to %ld, got '%.64s'", o->name,
             o->lo, o->hi, v);
  return usage_error(msg, usage);
}

/* One option o at argv[*i] (its value consumed); 0, -1 after --help, else the exit status. */
static int apply_option(const opt_def *o, int argc, char **argv, int *i, cli *a, const char *usage) {
  static char rollers[MAX_SETS][64];
  int status = 0;
  if (o->kind == OPT_HELP) {
    fputs(usage, stdout);
    return -1;
  }
  if (o->kind == OPT_FLAG) {
    *(int *)((char *)a + o->field) = 1;
    return 0;
  }
  if ((o->kind == OPT_SET || o->kind == OPT_ROLLERS) && a->nset == MAX_SETS)
    return usage_error("too many --set options", usage);
  if (o->kind == OPT_VARY && a->nvary > STUDY_MAX_KEYS)
    return usage_error("too many --vary options", usage);
  const char *v = option_value(argc, argv, i, usage, &status);
  if (!v) return status;
  switch (o->kind) {
    case OPT_STRING: *(const char **)((char *)a + o->field) = v; return 0;
    case OPT_SET: a->sets[a->nset] = set_shorthand(v, a->nset), a->nset++; return 0;
    case OPT_VARY: a->vary[a->nvary] = set_shorthand(v, MAX_SETS + a->nvary), a->nvary++; return 0;
    case OPT_ROLLERS:
      snprintf(rollers[a->nset], sizeof rollers[0], "run.rollers_box=%s", v);
      a->sets[a->nset] = rollers[a->nset];
      a->nset++;
      return 0;
    case OPT_WHOLE: return whole_option(o, v, a, usage);
    default: return 0;
  }
}

/* Parses argv after the command; returns 0, -1 after --help, or the exit status to stop
 * with. An option of another command, or of none, is a usage error (exit 2). */
static int parse_args(int argc, char **argv, cli *a) {
  const char *usage = usage_of(a->command);
  for (int i = 2; i < argc; i++) {
    const char *s = argv[i];
    char msg[256];
    const opt_def *o = s[0] == '-' && s[1] ? find_option(s) : NULL;
    if (o && !takes(o, a->command)) {
      snprintf(msg, sizeof msg, "option %s does not apply to %s", s, a->command);
      return usage_error(msg, usage);
    }
    if (o) {
      int st = apply_option(o, argc, argv, &i, a, usage);
      if (st) return st;
      continue;
    }
    if (s[0] == '-')
      snprintf(msg, sizeof msg, "unknown option '%s'", s);
    else if (!a->positional) {
      a->positional = s;
      continue;
    } else
      snprintf(msg, sizeof msg, "unexpected argument '%s'", s);
    return usage_error(msg, usage);
  }
  return 0;
}

static void print_version(void) {
  printf("hotbox %s\n", HOTBOX_VERSION);
  printf("  BLAS:      %s (%d threads)\n", openblas_get_config(), openblas_get_num_threads());
  printf("  CHOLMOD:   %d.%d.%d (SuiteSparse)\n", CHOLMOD_MAIN_VERSION, CHOLMOD_SUB_VERSION,
         CHOLMOD_SUBSUB_VERSION);
  printf("  SUNDIALS:  %s (IDA)\n", SUNDIALS_VERSION);
  printf("  assimp:    %u.%u.%u\n", aiGetVersionMajor(), aiGetVersionMinor(),
         aiGetVersionPatch());
  printf("  GSL:       %s\n", GSL_VERSION);
  printf("  MPI:       %s\n", study_mpi_available() ? "built in (hotbox study under mpirun)"
                                                    : "not built in (-DHOTBOX_MPI=ON)");
}

static int fail(const hb_error *err) {
  fprintf(stderr, "hotbox: error: %s\n", err->msg);
  return 1;
}

/* ---- solve --------------------------------------------------------------------------- */

/* What rep_write_solve and rep_print_solve report of a solved case. */
static rep_solve solve_report(case_def *cd, const double *t, const fem_stats *st, double wall_s) {
  return (rep_solve){case_name(cd), case_mesh_path(cd), case_mesh(cd), case_problem(cd),
                     case_probes(cd), case_num_probes(cd), t, st, case_import_s(cd), wall_s};
}

static int cmd_solve(const cli *a) {
  if (!a->positional) return usage_error("solve needs a CASE file", USAGE_SOLVE);
  hb_error err = {0};
  case_def *cd = NULL;
  double t0 = hb_time_s();
  if (case_load(a->positional, a->nset, a->sets, &cd, &err) < 0) return fail(&err);
  const mesh *m = case_mesh(cd);
  double *t = hb_calloc((size_t)mesh_num_nodes(m), sizeof *t, &err);
  int status = 1;
  hb_lock lock = HB_LOCK_NONE;
  const char *dir = a->out ? a->out : case_output_dir(cd);
  if (!t || hb_lock_dir(&lock, dir, &err) < 0) goto done; /* DIR usable before the solve */
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) t[i] = case_initial_temp_k(cd);
  fem_steady_opts o = *case_steady_opts(cd);
  o.verbose = !a->quiet;
  fem_stats st;
  if (fem_solve_steady(case_problem(cd), &o, t, &st, &err) < 0) goto done;
  rep_solve rs = solve_report(cd, t, &st, hb_time_s() - t0);
  if (rep_write_solve(dir, &rs, &err) < 0) goto done;
  if (!a->quiet) {
    rep_print_solve(stdout, &rs);
    printf("  wrote %s/{nodes.csv,field.vtu,summary.json}\n", dir);
  }
  status = st.converged ? 0 : 3;
  if (!st.converged) fprintf(stderr, "hotbox: warning: the steady solve did not converge\n");
done:
  if (status == 1) fail(&err);
  hb_lock_release(&lock);
  free(t);
  case_destroy(&cd);
  return status;
}

/* ---- export-ccx ---------------------------------------------------------------------- */

static int cmd_export_ccx(const cli *a) {
  if (!a->positional) return usage_error("export-ccx needs a CASE file", USAGE_CCX);
  if (!a->out) return usage_error("export-ccx needs --out DIR", USAGE_CCX);
  int solver = FEM_CCX_SPOOLES;
  if (a->ccx_solver && !strcmp(a->ccx_solver, "iterative-cholesky"))
    solver = FEM_CCX_ITERATIVE_CHOLESKY;
  else if (a->ccx_solver && strcmp(a->ccx_solver, "spooles"))
    return usage_error("--solver: expected spooles or iterative-cholesky", USAGE_CCX);
  hb_error err = {0};
  case_def *cd = NULL;
  if (case_load(a->positional, a->nset, a->sets, &cd, &err) < 0) return fail(&err);
  char path[4200];
  hb_lock lock = HB_LOCK_NONE;
  int rc = hb_lock_dir(&lock, a->out, &err);
  snprintf(path, sizeof path, "%s/%s.inp", a->out, case_name(cd));
  fem_ccx_opts co = {.solver = solver, .t_init_k = case_initial_temp_k(cd)};
  if (rc == HB_OK) rc = fem_write_ccx_opts(case_problem(cd), path, &co, &err);
  if (rc == HB_OK && !a->quiet) printf("wrote %s\n", path);
  hb_lock_release(&lock);
  case_destroy(&cd);
  return rc < 0 ? fail(&err) : 0;
}

/* ---- mesh ---------------------------------------------------------------------------- */

static int parse_triple(const char *s, double v[3]) {
  char extra;
  return s && sscanf(s, "%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &extra) == 3;
}

/* 20 M cells: gigabytes for the mesh alone and beyond a direct steady solve on one machine;
 * --force goes past it */
#define MESH_BLOCK_MAX_CELLS 20e6

/* --block NX,NY,NZ: whole numbers >= 1, at most MESH_BLOCK_MAX_CELLS cells unless force;
 * 0, or the exit status (2 usage, 1 error). */
static int block_counts(const char *block, int force, int n[3]) {
  double v[3];
  if (!parse_triple(block, v))
    return usage_error("--block NX,NY,NZ and --size LX,LY,LZ are both needed", USAGE_MESH);
  for (int i = 0; i < 3; i++) {
    if (!(v[i] >= 1 && v[i] <= INT_MAX && v[i] == floor(v[i])))
      return usage_error("--block NX,NY,NZ: whole numbers of cells >= 1", USAGE_MESH);
    n[i] = (int)v[i];
  }
  double cells = v[0] * v[1] * v[2];
  if (cells > MESH_BLOCK_MAX_CELLS && !force) {
    fprintf(stderr, "hotbox: error: --block %s: %.0f cells, more than %.0f million: add --force "
            "to generate it\n", block, cells, MESH_BLOCK_MAX_CELLS / 1e6);
    return 1;
  }
  return 0;
}

static void print_mesh(const mesh *m) {
  printf("%lld nodes, %lld cells, %d parts, %d surfaces\n", (long long)mesh_num_nodes(m),
         (long long)mesh_num_cells(m), mesh_num_parts(m), mesh_num_surfaces(m));
  hb_int *count = calloc((size_t)mesh_num_parts(m) + 1, sizeof *count);
  for (hb_int c = 0; count && c < mesh_num_cells(m); c++) count[mesh_cell_parts(m)[c]]++;
  for (int p = 0; p < mesh_num_parts(m); p++) {
    double jac, aspect;
    mesh_part_quality(m, p, &jac, &aspect);
    printf("  part %-13s %7lld cells, volume %.6g m^3, min scaled Jacobian %.3f, max aspect "
           "ratio %.2f\n", mesh_part_name(m, p), count ? (long long)count[p] : -1LL,
           mesh_part_volume(m, p), jac, aspect);
  }
  free(count);
  for (int s = 0; s < mesh_num_surfaces(m); s++)
    printf("  surface %-22s area %.6g m^2\n", mesh_surface_name(m, s), mesh_surface_area(m, s));
}

/* FILE.obj -> FILE.probes.csv (any other name: NAME.probes.csv). */
static void probes_path(const char *mesh_path, char *out, size_t n) {
  size_t len = strlen(mesh_path);
  const char *dot = strrchr(mesh_path, '.'), *slash = strrchr(mesh_path, '/');
  if (dot && (!slash || dot > slash) && dot != mesh_path) len = (size_t)(dot - mesh_path);
  snprintf(out, n, "%.*s.probes.csv", (int)len, mesh_path);
}

static int cmd_mesh_abb(const cli *a) {
  hb_error err = {0};
  mesh_abb_params p;
  int level;
  if (mesh_abb_level_parse(a->level, &level, &err) < 0) return usage_error(err.msg, USAGE_MESH);
  if (mesh_abb_params_load(a->params, a->nset, a->sets, &p, &err) < 0) return fail(&err);
  mesh *m = NULL;
  mesh_probe *probes = NULL;
  int nprobes = 0;
  double t0 = hb_time_s();
  int rc = mesh_abb_generate(&p, level, &m, &probes, &nprobes, &err);
  double t_gen = hb_time_s() - t0;
  if (rc == HB_OK && !a->quiet) {
    mesh_abb_geom g;
    mesh_abb_geometry(&p, &g, &err);
    printf("axle-box bearing, level %s (n_theta %d): generated in %.2f s\n",
           mesh_abb_level_name(level), p.level[level].n_theta, t_gen);
    printf("  on-apex: roller half-angle %.4f deg, axis tilt %.4f deg, raceway cones %.4f / "
           "%.4f deg; cage pocket half-angle %.3f deg\n", g.beta * 180 / HB_PI,
           g.alpha_m * 180 / HB_PI, g.alpha_i * 180 / HB_PI, g.alpha_o * 180 / HB_PI,
           g.theta_pocket * 180 / HB_PI);
    print_mesh(m);
    printf("  %d observation nodes located in their parts\n", nprobes);
  }
  const char *stem = a->out ? a->out : a->vtu;
  if (rc == HB_OK && a->out) rc = mesh_write_obj(m, a->out, &err);
  if (rc == HB_OK && stem) {
    char path[4200];
    probes_path(stem, path, sizeof path);
    rc = mesh_probes_write_csv(path, probes, nprobes, &err);
    if (rc == HB_OK && !a->quiet)
      printf("  wrote %s%s%s\n", a->out ? a->out : "", a->out ? ", " : "", path);
  }
  if (rc == HB_OK && a->vtu) {
    rc = rep_write_vtu(a->vtu, m, NULL, 0, &err);
    if (rc == HB_OK && !a->quiet) printf("  wrote %s\n", a->vtu);
  }
  if (rc == HB_OK && !a->quiet) printf("  total %.2f s\n", hb_time_s() - t0);
  free(probes);
  mesh_destroy(&m);
  return rc < 0 ? fail(&err) : 0;
}

static int cmd_mesh(const cli *a) {
  hb_error err = {0};
  mesh *m = NULL;
  int rc;
  if ((a->block || a->in) && (a->params || a->level))
    return usage_error("--params/--level generate the bearing: not with --block or --in",
                       USAGE_MESH);
  if (a->block && a->in) return usage_error("--block and --in exclude each other", USAGE_MESH);
  if (a->block) {
    double l[3];
    int n[3];
    if (!parse_triple(a->size, l))
      return usage_error("--block NX,NY,NZ and --size LX,LY,LZ are both needed", USAGE_MESH);
    int st = block_counts(a->block, a->force, n);
    if (st) return st;
    rc = mesh_block(n[0], n[1], n[2], l[0], l[1], l[2], &m, &err);
  } else if (a->in) {
    mesh_import_opts o = {0};
    if (a->bonded && strcmp(a->bonded, "all"))
      return usage_error("--bonded: only 'all' is accepted here", USAGE_MESH);
    o.bond_all = a->bonded != NULL;
    rc = mesh_import(a->in, &o, &m, &err);
  } else {
    if (a->size || a->bonded)
      return usage_error("--size needs --block, --bonded needs --in", USAGE_MESH);
    return cmd_mesh_abb(a);
  }
  if (rc == HB_OK) rc = mesh_check(m, &err);
  if (rc == HB_OK && !a->quiet) print_mesh(m);
  if (rc == HB_OK && a->out) rc = mesh_write_obj(m, a->out, &err);
  if (rc == HB_OK && a->vtu) rc = rep_write_vtu(a->vtu, m, NULL, 0, &err);
  mesh_destroy(&m);
  return rc < 0 ? fail(&err) : 0;
}

/* ---- dynamics ------------------------------------------------------------------------ */

/* Set by SIGINT, SIGTERM and SIGHUP; the sample callback stops the run when it sees it
 * (outputs and checkpoints are then written as for Ctrl-C). (A signal handler can reach
 * nothing else: the one piece of global state of the program.) */
static volatile sig_atomic_t dyn_interrupted;
static void dyn_on_sigint(int sig) {
  (void)sig;
  dyn_interrupted = 1;
}

/* The signals that stop a run cleanly: Ctrl-C, kill's default, a closed terminal. */
static const int STOP_SIGNALS[3] = {SIGINT, SIGTERM, SIGHUP};

/* Ctrl-C (and SIGTERM, SIGHUP) sets dyn_interrupted (sa_flags extra, e.g. SA_RESETHAND);
 * old[3] restores them (restore_sigint). */
static void catch_sigint(int flags, struct sigaction old[3]) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = dyn_on_sigint;
  sa.sa_flags = flags;
  sigemptyset(&sa.sa_mask);
  dyn_interrupted = 0;
  for (int i = 0; i < 3; i++) sigaction(STOP_SIGNALS[i], &sa, &old[i]);
}

static void restore_sigint(const struct sigaction old[3]) {
  for (int i = 0; i < 3; i++) sigaction(STOP_SIGNALS[i], &old[i], NULL);
}

static int cmd_dynamics(const cli *a) {
  if (!a->positional) return usage_error("dynamics needs a CASE file", USAGE_DYNAMICS);
  hb_error err = {0};
  case_dyn *cd = hb_calloc(1, sizeof *cd, &err);
  dyn_model *m = NULL;
  int status = 1;
  hb_lock lock = HB_LOCK_NONE;
  if (!cd) goto done;
  if (case_dyn_load(a->positional, a->nset, a->sets, cd, &err) < 0) goto done;
  if (dyn_model_create(&cd->model, &m, &err) < 0) {
    hb_error_prefix(&err, "%s", a->positional);
    goto done;
  }
  const char *dir = a->out ? a->out : cd->output;
  if (hb_lock_dir(&lock, dir, &err) < 0) goto done;
  struct sigaction old[3];
  catch_sigint(SA_RESETHAND, old); /* a second Ctrl-C kills at once (e.g. during the set-up) */
  run_dyn_opts o = {.stop = &dyn_interrupted,
                    .progress = !a->quiet && isatty(STDERR_FILENO),
                    .log = a->quiet ? NULL : stderr,
                    .print = !a->quiet,
                    .vibration = a->vibration};
  double t_last_s = 0;
  int rc = run_dynamics(cd, m, dir, &o, &t_last_s, &err);
  restore_sigint(old);
  if (rc < 0) goto done;
  status = dyn_interrupted ? 130 : 0;
  if (dyn_interrupted)
    fprintf(stderr, "hotbox: interrupted: results up to t = %g s written\n", t_last_s);
done:
  if (status == 1) fail(&err);
  hb_lock_release(&lock);
  dyn_model_destroy(&m);
  free(cd);
  return status;
}

/* ---- run ----------------------------------------------------------------------------- */

typedef struct run_progress_state {
  int tty;
  char stage[32];
  int last_pct;
} run_progress_state;

static int run_on_progress(const char *stage, double fraction, void *user) {
  run_progress_state *ps = user;
  int pct = (int)(100 * fraction);
  if (ps->tty && (strcmp(stage, ps->stage) || pct != ps->last_pct)) {
    fprintf(stderr, "\r  %-10s %3d %%", stage, pct);
    snprintf(ps->stage, sizeof ps->stage, "%s", stage);
    ps->last_pct = pct;
  }
  return dyn_interrupted != 0;
}

static void print_run(const run_case *rc, const double *t, const run_steady_result *r,
                      const run_band_result *band, const char *dir) {
  const case_def *cd = run_case_thermal(rc);
  const mesh *m = case_mesh(cd);
  printf("run %s: %.0f km/h, ambient %.1f °C: friction %.1f W (inside row %.1f W, outside "
         "row %.1f W), %d coupling iteration(s), dynamics cache %s\n",
         case_name(cd), r->speed_m_s * 3.6, r->ambient_k - HB_KELVIN_OFFSET, r->power_w,
         r->row[0].power.total_w, r->row[1].power.total_w, r->iterations,
         r->cache == DYN_CACHE_HIT ? "hit" : r->cache == DYN_CACHE_OFF ? "off" : "miss");
  for (int k = 0; k < RUN_ROWS; k++)
    printf("  %s row: contact %.2f °C, base oil %.1f mm²/s, M = %.3f N m (rolling %.3f, "
           "sliding %.3f), F_r mean %.1f kN\n",
           k ? "outside" : "inside ", r->row[k].contact_temp_k - HB_KELVIN_OFFSET,
           r->row[k].viscosity_m2_s * 1e6, r->row[k].moment.m_nm, r->row[k].moment.m_rr_nm,
           r->row[k].moment.m_sl_nm, r->row[k].fr_mean_n / 1e3);
  printf("  cavity %.2f °C; films W/m²K: box exterior %.1f, inner ring %.0f, rollers %.0f, "
         "outer ring %.0f\n",
         r->cavity_temp_k - HB_KELVIN_OFFSET, r->films.exterior_h_w_m2k,
         r->films.inner_ring_h_w_m2k, r->films.roller_h_w_m2k, r->films.outer_ring_h_w_m2k);
  printf("  energy: in %.6g W, out %.6g W, imbalance %.2e; time: dynamics %.2f s, FE %.2f s, "
         "total %.2f s\n",
         r->fem.power_in_w, r->fem.power_out_w, r->fem.imbalance_rel, r->t_dynamics_s,
         r->t_solve_s, r->t_total_s);
  printf("  part means °C:");
  for (int part = 0; part < mesh_num_parts(m); part++) {
    double lo, hi, mean;
    rep_part_temps(m, part, t, &lo, &hi, &mean);
    printf(" %s %.1f%s", mesh_part_name(m, part), mean - HB_KELVIN_OFFSET,
           part + 1 < mesh_num_parts(m) ? "," : "\n");
  }
  if (band)
    printf("  band: friction %.1f / %.1f / %.1f W (low / nominal / high), %d + %d + %d "
           "coupling iterations\n",
           band->res[RUN_BAND_LOW].power_w, r->power_w, band->res[RUN_BAND_HIGH].power_w,
           r->iterations, band->res[RUN_BAND_LOW].iterations,
           band->res[RUN_BAND_HIGH].iterations);
  printf("  wrote %s/{nodes.csv,field.vtu,summary.json,plots/}\n", dir);
}

static int cmd_run(const cli *a) {
  if (!a->positional) return usage_error("run needs a CASE file", USAGE_RUN);
  hb_error err = {0};
  run_case *rc = NULL;
  double *t = NULL;
  run_band_result band;
  memset(&band, 0, sizeof band);
  int status = 1;
  hb_lock lock = HB_LOCK_NONE;
  struct sigaction old[3];
  catch_sigint(0, old);
  if (run_case_load(a->positional, a->nset, a->sets, &rc, &err) < 0) goto done;
  const char *dir = a->out ? a->out : run_case_output_dir(rc);
  if (hb_lock_dir(&lock, dir, &err) < 0) goto done; /* DIR usable before the solve */
  for (int e = 0; e < 3; e++) {
    band.temp_k[e] = hb_calloc((size_t)run_num_dofs(rc), sizeof(double), &err);
    if (!band.temp_k[e]) goto done;
  }
  t = band.temp_k[0];
  run_progress_state ps = {.tty = !a->quiet && isatty(STDERR_FILENO), .last_pct = -1};
  run_opts o = {.progress = run_on_progress, .user = &ps, .log = a->quiet ? NULL : stderr};
  int r = a->band ? run_steady_band(rc, &o, &band, &err) : run_steady(rc, &o, t, &band.res[0], &err);
  if (ps.tty) fputc('\n', stderr);
  if (r < 0) {
    if (r == HB_ERR_INTERRUPT) status = 130;
    goto done;
  }
  if (run_write_steady(rc, dir, t, &band.res[0], a->band ? &band : NULL, &err) < 0) goto done;
  if (!a->quiet) print_run(rc, t, &band.res[0], a->band ? &band : NULL, dir);
  status = 0;
done:
  restore_sigint(old);
  if (status == 1 || status == 130) fail(&err);
  hb_lock_release(&lock);
  for (int e = 0; e < 3; e++) free(band.temp_k[e]);
  run_case_destroy(&rc);
  return status;
}

static int cmd_transient(const cli *a) {
  if (!a->positional) return usage_error("transient needs a CASE file", USAGE_TRANSIENT);
  if (!a->profile) return usage_error("transient needs --profile CSV", USAGE_TRANSIENT);
  hb_error err = {0};
  run_case *rc = NULL;
  case_profile *prof = NULL;
  int status = 1;
  hb_lock lock = HB_LOCK_NONE;
  struct sigaction old[3];
  catch_sigint(0, old);
  if (case_profile_read(a->profile, &prof, &err) < 0) goto done;
  if (run_case_load(a->positional, a->nset, a->sets, &rc, &err) < 0) goto done;
  if (run_transient_check_plan(rc, prof, a->profile, a->force, &err) < 0) goto done;
  run_progress_state ps = {.tty = !a->quiet && isatty(STDERR_FILENO), .last_pct = -1};
  run_opts o = {.progress = run_on_progress, .user = &ps, .log = a->quiet ? NULL : stderr};
  const char *dir = a->out ? a->out : run_case_output_dir(rc);
  if (hb_lock_dir(&lock, dir, &err) < 0) goto done;
  run_transient_opts to = {.run = &o, .dir = dir, .resume = a->resume};
  fem_transient_stats st;
  memset(&st, 0, sizeof st);
  int r = run_transient(rc, prof, &to, &st, &err);
  if (ps.tty) fputc('\n', stderr);
  if (r < 0 && r != HB_ERR_INTERRUPT) goto done;
  if (!a->quiet)
    printf("transient %s: t = %.0f s of %.0f s%s; IDA %ld steps, %ld factorisations, %ld "
           "solves, %ld residuals; energy in %.6g J, out %.6g J, stored %.6g J, imbalance "
           "%.2e; %.1f s\n  wrote %s/{history.csv,summary.json,checkpoint.bin,plots/}\n",
           case_name(run_case_thermal(rc)), st.t_s, case_profile_duration_s(prof),
           r == HB_ERR_INTERRUPT ? " (INTERRUPTED: --resume continues)" : "", st.steps,
           st.factorizations, st.solves, st.residuals, st.energy_in_j, st.energy_out_j,
           st.stored_j, st.imbalance_rel, st.t_total_s, dir);
  status = r == HB_ERR_INTERRUPT ? 130 : 0;
done:
  restore_sigint(old);
  if (status == 1) fail(&err);
  hb_lock_release(&lock);
  run_case_destroy(&rc);
  case_profile_destroy(&prof);
  return status;
}

/* ---- study ---------------------------------------------------------------------------- */

/* ---- rom ------------------------------------------------------------------------------ */

static int cmd_rom(const cli *a) {
  if (!a->positional) return usage_error("rom needs a CASE file", USAGE_ROM);
  if (!a->profile) return usage_error("rom needs --profile CSV", USAGE_ROM);
  hb_error err = {0};
  run_case *rc = NULL;
  case_profile *prof = NULL;
  run_rom *rom = NULL;
  hb_lock lock = HB_LOCK_NONE;
  int status = 1;
  if (case_profile_read(a->profile, &prof, &err) < 0) goto done;
  if (run_case_load(a->positional, a->nset, a->sets, &rc, &err) < 0) goto done;
  if (run_profile_check_speeds(rc, prof, a->profile, &err) < 0) goto done;
  char dir[4200];
  snprintf(dir, sizeof dir, "%s/rom", run_case_output_dir(rc));
  const char *out = a->out ? a->out : dir;
  if (hb_lock_dir(&lock, out, &err) < 0) goto done; /* before the ROM is built */
  run_opts o = {.log = a->quiet ? NULL : stderr};
  run_rom_opts ro = {.rebuild = a->rebuild};
  if (run_rom_get(rc, &o, &ro, &rom, &err) < 0) goto done;
  double worst = 0;
  double t0 = hb_time_s();
    if (run_rom_profile(rc, rom, prof, 60, out, a->compare, &worst, NULL, &err) < 0) goto done;
  fem_rom_info in;
  fem_rom_get_info(run_rom_model(rom), &in);
  if (!a->quiet) {
    printf("rom %s: %d basis vectors of %d candidates (estimate %.3g K, steady check %.3g K), "
           "%s in %.1f s; profile of %.0f s simulated in %.3f s\n",
           case_name(run_case_thermal(rc)), in.dim, in.candidates, in.est_err, in.steady_err,
           run_rom_from_cache(rom) ? "loaded" : "built", run_rom_time_s(rom),
           case_profile_duration_s(prof), hb_time_s() - t0);
    if (a->compare) printf("  against %s: max |ROM - full| = %.4f K\n", a->compare, worst);
    printf("  wrote %s/{history.csv,summary.json}\n", out);
  }
  status = 0;
done:
  if (status == 1) fail(&err);
  hb_lock_release(&lock);
  run_rom_destroy(&rom);
  run_case_destroy(&rc);
  case_profile_destroy(&prof);
  return status;
}

static int cmd_study(const cli *a) {
  if (!a->positional) return usage_error("study needs a CASE file", USAGE_STUDY);
  if (!a->out) return usage_error("study needs --out DIR", USAGE_STUDY);
  hb_error err = {0};
  study_spec *s = NULL;
  if (study_spec_parse(a->nvary, a->vary, a->force, &s, &err) < 0)
    return usage_error(err.msg, USAGE_STUDY); /* --vary and --force are the command line's */
  struct sigaction old[3];
  catch_sigint(0, old);
  study_opts o = {.case_path = a->positional,
                  .nset = a->nset,
                  .sets = a->sets,
                  .profile = a->profile,
                  .band = a->band,
                  .jobs = a->jobs ? a->jobs : 1,
                  .quiet = a->quiet,
                  .out = a->out,
                  .interrupted = &dyn_interrupted};
  int failed = 0, root = 1;
  int r = study_run(s, &o, &failed, &root, &err);
  restore_sigint(old);
  int n = study_spec_num_cases(s);
  study_spec_destroy(&s);
  if (r == HB_ERR_INTERRUPT) {
    if (root) fail(&err);
    return 130;
  }
  if (r < 0) return fail(&err);
  if (!root) return failed ? 3 : 0;
  if (!a->quiet)
    printf("study: %d cases, %d done, %d failed\n  wrote %s/{study.csv,study.json,cases/,plots/}\n",
           n, n - failed, failed, a->out);
  if (failed) fprintf(stderr, "hotbox: %d of %d cases failed (study.csv: status, error)\n", failed, n);
  return failed ? 3 : 0;
}

/* ---- synth --------------------------------------------------------------------------- */

/* "motor:1.2:1.1,trailer:1:0.9" into o's per-type truth. */
static int parse_truth(const char *spec, fleet_synth_opts *o, hb_error *err) {
  char buf[512];
  snprintf(buf, sizeof buf, "%s", spec);
  for (char *save = NULL, *e = strtok_r(buf, ",", &save); e; e = strtok_r(NULL, ",", &save)) {
    char type[16];
    double inst, fs;
    fleet_car_type ty;
    int used = 0;
    if (sscanf(e, " %15[a-z]:%lf:%lf %n", type, &inst, &fs, &used) != 3 || e[used] ||
        fleet_car_type_parse(type, &ty) < 0 || !(inst > 0) || !(fs > 0))
      return hb_fail(err, HB_ERR_PARSE,
                     "--truth: '%s': expected <motor|trailer>:<installation factor>:<friction "
                     "scale> with positive numbers",
                     e);
    o->installation_factor[ty] = inst, o->friction_scale[ty] = fs;
  }
  return HB_OK;
}

/* Every planted effect plantable and on some sensor of synth's train. */
static int check_effects_on_train(const diag_effect_list *l, int ncar, const fleet_synth_car *cars,
                                  hb_error *err) {
  static fleet_sensor s[FLEET_MAX_SENSORS];
  int n = 0;
  HB_CALL(fleet_synth_sensors(ncar, cars, s, FLEET_MAX_SENSORS, &n, err));
  return diag_effect_list_check(l, n, s, err);
}

static int cmd_synth(const cli *a) {
  if (!a->positional) return usage_error("synth needs a CASE file", USAGE_SYNTH);
  if (!a->days) return usage_error("synth needs --days N (whole days, 1..3650)", USAGE_SYNTH);
  if (!a->out) return usage_error("synth needs --out REC.csv", USAGE_SYNTH);
  hb_error err = {0};
  fleet_synth_car cars[FLEET_SYNTH_MAX_CARS];
  int ncar = 0;
  if (a->train && fleet_synth_parse_train(a->train, cars, FLEET_SYNTH_MAX_CARS, &ncar, &err) < 0)
    return usage_error(err.msg, USAGE_SYNTH);
  fleet_synth_opts o = {.days = a->days, .seed = (unsigned long)a->seed, .n_cars = ncar,
                        .cars = cars, .service_day = a->profile, .log = a->quiet ? NULL : stderr};
  if (a->truth && parse_truth(a->truth, &o, &err) < 0) return usage_error(err.msg, USAGE_SYNTH);
  static diag_effect_list effects;
  if (a->effect) {
    if (diag_effect_list_parse(a->effect, &effects, &err) < 0 ||
        check_effects_on_train(&effects, ncar, cars, &err) < 0)
      return usage_error(err.msg, USAGE_SYNTH);
    o.perturb = diag_effects_perturb_cb, o.perturb_user = &effects, o.truth_effects = a->effect;
  }
  fleet_synth_stats st;
  if (fleet_synth_write(a->positional, a->nset, a->sets, &o, a->out, &st, &err) < 0)
    return fail(&err);
  if (!a->quiet)
    printf("synth: %ld samples x %d sensors (%ld days, %d trips), %.2f %% missing; model %s, "
           "train %.1f s, simulations %.1f s\n  wrote %s\n",
           st.samples, st.sensors, a->days, st.trips,
           100.0 * st.missing / ((double)st.samples * st.sensors),
           st.rom_from_cache ? "loaded" : "built", st.t_train_s, st.t_simulate_s, a->out);
  return 0;
}

/* ---- compare ------------------------------------------------------------------------- */

static void compare_print(const fleet_rec *rec, const diag_compare *cmp) {
  int nm = diag_compare_num_mismatches(cmp);
  printf("compare: %d mismatch%s\n", nm, nm == 1 ? "" : "es");
  for (int k = 0; k < nm; k++) {
    const diag_mismatch *m = diag_compare_mismatch(cmp, k);
    printf("  %d. %s %s: %+.2f K (%s) from day %.0f %.1f h, regime %s, p = %.2g", k + 1,
           diag_scope_name(m->scope), m->group, m->magnitude_k, m->signature,
           floor(m->start_s / 86400), fmod(m->start_s, 86400) / 3600, m->regime, m->p_value);
    for (int q = 0; q < m->n_corr; q++)
      printf("%s%s", q ? ", " : "; with ", diag_regressor_name(m->corr[q]));
    printf("\n");
  }
  (void)rec;
}

/* What compare and diagnose share: the recording read for the case, the train and its
 * model, the calibration (types left at the estimates), the sensor model checked at the fit. */
typedef struct fit_session {
  fleet_rec *rec;
  fleet_train *t;
  fleet_calib *cal;
  int sm;
  double sm_build, sm_gap, gap_fit, tol_k;
  double t_read, t_train, t_calib; /* seconds */
} fit_session;

static void fit_session_close(fit_session *f) {
  fleet_calib_destroy(&f->cal);
  fleet_train_destroy(&f->t);
  fleet_rec_destroy(&f->rec);
}

/* 0, or the exit status (2 usage, 1 error with err set). */
typedef int (*rec_check_fn)(const fleet_rec *r, const char *path, double train_days,
                            hb_error *err);

static int fit_session_open(const cli *a, const char *usage, long min_samples, rec_check_fn check,
                            fit_session *f, hb_error *err) {
  memset(f, 0, sizeof *f);
  if (!a->positional) {
    char msg[64];
    snprintf(msg, sizeof msg, "%s needs a CASE file", a->command);
    return usage_error(msg, usage);
  }
  if (!a->recordings) {
    char msg[64];
    snprintf(msg, sizeof msg, "%s needs --recordings REC.csv", a->command);
    return usage_error(msg, usage);
  }
  fleet_calib_opts co = fleet_calib_opts_default();
  if (a->train_days) {
    char *end;
    co.train_days = strtod(a->train_days, &end);
    if (*end || end == a->train_days || !(co.train_days > 0))
      return usage_error("--train-days: expected a positive number of days", usage);
  }
  FILE *log = a->quiet ? NULL : stderr;
  co.log = log;
  double t0 = hb_time_s();
  if (fleet_rec_read_for_case(a->recordings, a->positional, a->nset, a->sets, log, &f->rec, err) < 0)
    return 1;
  if (fleet_rec_num_samples(f->rec) < min_samples) {
    hb_fail(err, HB_ERR_VALUE, "%s: %ld samples, expected at least %ld (the shortest effect "
            "searched and as much before it)", a->recordings, fleet_rec_num_samples(f->rec),
            min_samples);
    return 1;
  }
  if (check && check(f->rec, a->recordings, co.train_days, err) < 0) return 1;
  double tr = hb_time_s();
  f->t_read = tr - t0;
  if (fleet_train_create(a->positional, a->nset, a->sets, f->rec, FLEET_MODEL_SENSOR, log, &f->t,
                         err) < 0)
    return 1;
  double tt = hb_time_s();
  f->t_train = tt - tr;
  if (fleet_calibrate(f->t, &co, &f->cal, err) < 0) return 1;
  f->tol_k = fleet_train_cfg_rom_tol_k(fleet_train_config(f->t));
  fleet_train_sensor_model(f->t, &f->sm, &f->sm_build, &f->sm_gap);
  if (fleet_train_check_sensor_model(f->t, &f->gap_fit, err) < 0) return 1;
  if (log && f->sm)
    fprintf(log, "train: sensor model at the fitted calibration: within %.3f K of the ROM over "
            "the first day%s\n", f->gap_fit, f->gap_fit > f->tol_k ? " (more than [train] "
            "rom_tol_k: the fit may be off by as much)" : "");
  f->t_calib = hb_time_s() - tt;
  return 0;
}

/* DIR: --out, else <the case's output>/<sub>. */
static void session_dir(const cli *a, fit_session *f, const char *sub, char *dir, size_t n) {
  fleet_car_type ty = fleet_train_has_type(f->t, FLEET_TRAILER) ? FLEET_TRAILER : FLEET_MOTOR;
  snprintf(dir, n, "%s/%s", run_case_output_dir(fleet_train_case(f->t, ty)), sub);
  if (a->out) snprintf(dir, n, "%s", a->out);
}

static int cmd_compare(const cli *a) {
  hb_error err = {0};
  fit_session f;
  diag_compare *cmp = NULL;
  double **sim = NULL;
  diag_compare_opts dopt;
  diag_compare_opts_default(&dopt);
  hb_lock lock = HB_LOCK_NONE;
  char dir[4200];
  int status = fit_session_open(a, USAGE_COMPARE, 2 * dopt.min_post_samples, NULL, &f, &err);
  if (status) goto done;
  status = 1;
  session_dir(a, &f, "compare", dir, sizeof dir);
  if (hb_lock_dir(&lock, dir, &err) < 0) goto done;
  double tc = hb_time_s(), ta;
  int ns = fleet_rec_num_sensors(f.rec);
  if (!(sim = hb_calloc((size_t)ns, sizeof *sim, &err))) goto done;
  for (int s = 0; s < ns; s++) sim[s] = (double *)fleet_calib_sim_k(f.cal, s);
  diag_compare_input in = {.rec = f.rec,
                           .sim_k = (const double *const *)sim,
                           .speed_m_s = fleet_train_speed_m_s(f.t),
                           .ambient_k = fleet_train_ambient_k(f.t),
                           .n_train = fleet_calib_num_train_samples(f.cal)};
  if (diag_compare_run(&in, &dopt, &cmp, &err) < 0) goto done;
  ta = hb_time_s();
  const run_rom *rom = fleet_train_rom(f.t);
  diag_compare_result res = {.case_path = a->positional,
                             .rec_path = a->recordings,
                             .rec = f.rec,
                             .calib = f.cal,
                             .cmp = cmp,
                             .speed_m_s = fleet_train_speed_m_s(f.t),
                             .rom_path = run_rom_path(rom),
                             .rom_dim = fleet_train_dim(f.t),
                             .rom_from_cache = run_rom_from_cache(rom),
                             .sensor_model = f.sm,
                             .sensor_gap_start_k = f.sm_gap,
                             .sensor_gap_fitted_k = f.gap_fit,
                             .sensor_tol_k = f.tol_k,
                             .sensor_build_s = f.sm_build,
                             .time_name = {"read", "train_and_rom", "calibration", "analysis",
                                           "rom_build_or_load"},
                             .time_s = {f.t_read, f.t_train, f.t_calib, ta - tc, run_rom_time_s(rom)}};
  fleet_train_sim_stats(f.t, &res.sims, &res.sim_s, &res.sim_days);
  if (diag_compare_write(dir, &res, &err) < 0) goto done;
  if (!a->quiet) {
    compare_print(f.rec, cmp);
    printf("  read %.1f s, train and model %.1f s, calibration %.1f s, analysis %.1f s\n"
           "  wrote %s/{compare.json,report.md,*.png}\n",
           f.t_read, f.t_train, f.t_calib, ta - tc, dir);
  }
  status = diag_compare_num_mismatches(cmp) ? 4 : 0;
done:
  if (status == 1) fail(&err);
  hb_lock_release(&lock);
  free(sim);
  diag_compare_destroy(&cmp);
  fit_session_close(&f);
  return status;
}

/* ---- diagnose ------------------------------------------------------------------------ */

static void diagnose_print(const diag_diagnosis *d) {
  int ne = diag_diagnosis_num_effects(d);
  printf("diagnose: %s", ne ? "missing physics" : "adequate");
  printf(ne ? " (%d effect%s)\n" : "\n", ne, ne == 1 ? "" : "s");
  for (int k = 0; k < ne; k++) {
    const diag_candidate *c = diag_diagnosis_effect(d, k);
    const diag_mech *m = c->effect.mech;
    printf("  %d. %s at %s: %s = %.4g +- %.2g %s", k + 1, m->id, c->target, m->param[0].key,
           c->effect.value[0], c->se[0], m->param[0].unit);
    if (m->onset) printf(", from day %.2f", c->effect.onset_s / 86400);
    printf("; held-out RMSE %.2f -> %.2f °C, ΔBIC %+.0f\n", c->rmse_held_before_k,
           c->rmse_held_after_k, c->delta_bic);
  }
}

/* What a diagnosis needs of a recording before any model is built: two sensors with samples
 * (a mismatch is located against a sensor's peers) and a held-out part of at least a day
 * after the training days (a candidate is accepted on data it was not fitted to). */
static int diagnose_check(const fleet_rec *r, const char *path, double train_days, hb_error *err) {
  int ns = fleet_rec_num_sensors(r), live = ns - fleet_rec_num_empty_sensors(r);
  if (live < 2)
    return hb_fail(err, HB_ERR_VALUE, "%s: %d of %d sensor%s %s samples; diagnose needs at "
                   "least two (a mismatch is located against a sensor's peers)", path, live, ns,
                   ns == 1 ? "" : "s", live == 1 ? "has" : "have");
  long n = fleet_rec_num_samples(r);
  const double *t = fleet_rec_time_s(r);
  /* as fleet_calibrate: half the record in whole days, 1 to 7 */
  double days = (t[n - 1] - t[0]) / 86400,
         fit = train_days > 0 ? train_days : fmin(7.0, fmax(1.0, floor(days / 2)));
  if (days < fit + 1)
    return hb_fail(err, HB_ERR_VALUE, "%s: %.2f days of samples; diagnose fits on the first %.1f "
                   "days and tests every candidate on the rest, so it needs at least %.1f days",
                   path, days, fit, fit + 1);
  return HB_OK;
}

static int cmd_diagnose(const cli *a) {
  hb_error err = {0};
  fit_session f;
  diag_diagnosis *d = NULL;
  diag_fit_opts o;
  diag_fit_opts_default(&o);
  if (a->max_fits) o.max_fits = a->max_fits;
  double t0 = hb_time_s();
  hb_lock lock = HB_LOCK_NONE;
  char dir[4200];
  int status = fit_session_open(a, USAGE_DIAGNOSE, 2 * o.compare.min_post_samples, diagnose_check,
                                &f, &err);
  if (status) goto done;
  status = 1;
  session_dir(a, &f, "diagnose", dir, sizeof dir);
  if (hb_lock_dir(&lock, dir, &err) < 0) goto done; /* before the diagnosis' refits */
  o.log = a->quiet ? NULL : stderr;
  double td = hb_time_s();
  if (diag_diagnose(f.t, f.cal, &o, &d, &err) < 0) goto done;
  diag_diagnosis_result res = {.case_path = a->positional,
                               .rec_path = a->recordings,
                               .rec = f.rec,
                               .calib = f.cal,
                               .diag = d,
                               .speed_m_s = fleet_train_speed_m_s(f.t),
                               .time_s = {f.t_read + f.t_train, f.t_calib, hb_time_s() - td,
                                          hb_time_s() - t0},
                               .rom_s = run_rom_time_s(fleet_train_rom(f.t))};
  if (diag_diagnosis_write(dir, &res, &err) < 0) goto done;
  if (!a->quiet) {
    diagnose_print(d);
    printf("  read and model %.1f s, calibration %.1f s, diagnosis %.1f s\n"
           "  wrote %s/{diagnosis.json,report.md,report.html,*.png}\n",
           res.time_s[0], res.time_s[1], res.time_s[2], dir);
  }
  status = diag_diagnosis_num_effects(d) ? 4 : 0;
done:
  if (status == 1) fail(&err);
  hb_lock_release(&lock);
  diag_diagnosis_destroy(&d);
  fit_session_close(&f);
  return status;
}

int main(int argc, char **argv) {
  if (argc < 2) return usage_error("no command given", USAGE);
  if (!strcmp(argv[1], "--version")) {
    print_version();
    return 0;
  }
  if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
    fputs(USAGE, stdout);
    return 0;
  }
  cli a = {.command = argv[1]};
  if (!usage_of(a.command)) {
    char msg[256];
    snprintf(msg, sizeof msg, "unknown command '%s'", a.command);
    return usage_error(msg, USAGE);
  }
  int rc = parse_args(argc, argv, &a);
  if (rc) return rc < 0 ? 0 : rc;
  if (!strcmp(a.command, "solve")) return cmd_solve(&a);
  if (!strcmp(a.command, "export-ccx")) return cmd_export_ccx(&a);
  if (!strcmp(a.command, "dynamics")) return cmd_dynamics(&a);
  if (!strcmp(a.command, "run")) return cmd_run(&a);
  if (!strcmp(a.command, "transient")) return cmd_transient(&a);
  if (!strcmp(a.command, "study")) return cmd_study(&a);
  if (!strcmp(a.command, "rom")) return cmd_rom(&a);
  if (!strcmp(a.command, "synth")) return cmd_synth(&a);
  if (!strcmp(a.command, "compare")) return cmd_compare(&a);
  if (!strcmp(a.command, "diagnose")) return cmd_diagnose(&a);
  return cmd_mesh(&a);
}
