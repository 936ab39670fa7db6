/* The --vary grid (study_spec): ranges include their end to 1e-9 of a step and no more
 * (0:0.1:0.3 has 4 values despite 0.1 + 0.1 + 0.1 > 0.3 in binary), the grid order (first
 * key slowest), the coarse-to-fine run order (the middle first, every case once), the
 * predecessor tree (every case's predecessor runs before it, is its nearest such case, and
 * never crosses a model-fixing key), and the bad specs' messages. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "study/study.h"
#include "testutil.h"

static study_spec *parse(int n, const char *const *v, int force) {
  hb_error err = {0};
  study_spec *s = NULL;
  if (study_spec_parse(n, v, force, &s, &err) < 0) {
    printf("FAIL parse: %s\n", err.msg);
    return NULL;
  }
  return s;
}

static void expect_error(const char *arg, const char *fragment) {
  hb_error err = {0};
  study_spec *s = NULL;
  const char *v[1] = {arg};
  int r = study_spec_parse(1, v, 0, &s, &err);
  CHECK(r < 0 && strstr(err.msg, fragment), "'%s' fails naming '%s' (got '%s')", arg, fragment, err.msg);
  study_spec_destroy(&s);
}

int main(void) {
  /* ranges and lists */
  const char *r1[] = {"run.speed_kmh=0:0.1:0.3"};
  study_spec *s = parse(1, r1, 0);
  CHECK(s && study_spec_num_cases(s) == 4, "0:0.1:0.3 has 4 values");
  if (s) CHECK(!strcmp(study_spec_key(s, 0)->values[3], "0.3"), "the last is printed 0.3 (got %s)", study_spec_key(s, 0)->values[3]);
  study_spec_destroy(&s);
  const char *r2[] = {"run.speed_kmh=0:10:65"};
  s = parse(1, r2, 0);
  CHECK(s && study_spec_num_cases(s) == 7, "0:10:65 stops at 60 (7 values)");
  study_spec_destroy(&s);
  const char *l1[] = {"heat.moment= instant , peak"};
  s = parse(1, l1, 0);
  CHECK(s && study_spec_num_cases(s) == 2 && !strcmp(study_spec_key(s, 0)->values[0], "instant") &&
            !strcmp(study_spec_key(s, 0)->values[1], "peak"),
        "a list of words, spaces trimmed");
  CHECK(s && !study_spec_key(s, 0)->fixes_model, "heat.moment does not reload the model");
  study_spec_destroy(&s);

  /* a 3 x 4 grid: index order, run order, predecessors */
  const char *g[] = {"flat.length_mm=0,30,60", "run.speed_kmh=50:100:350"};
  s = parse(2, g, 0);
  CHECK(s && study_spec_num_cases(s) == 12, "3 x 4 = 12 cases");
  if (s) {
    CHECK(study_spec_index(s, 7, 0) == 1 && study_spec_index(s, 7, 1) == 3, "case 7 = (30 mm, 350 km/h): first key slowest");
    int seen[12] = {0}, pos[12];
    for (int i = 0; i < 12; i++) seen[study_spec_order(s, i)]++, pos[study_spec_order(s, i)] = i;
    int once = 1;
    for (int c = 0; c < 12; c++) once &= seen[c] == 1;
    CHECK(once, "the run order holds every case once");
    CHECK(study_spec_order(s, 0) == 1 * 4 + 1, "the middle of both keys (30 mm, 150 km/h) runs first");
    CHECK(study_spec_predecessor(s, study_spec_order(s, 0)) == -1, "the first case starts cold");
    int before = 1, nearest = 1;
    for (int c = 0; c < 12; c++) {
      int p = study_spec_predecessor(s, c);
      if (c == study_spec_order(s, 0)) continue;
      before &= p >= 0 && pos[p] < pos[c];
      if (p < 0) continue;
      double dp = abs(study_spec_index(s, p, 0) - study_spec_index(s, c, 0)) / 2.0 +
                  abs(study_spec_index(s, p, 1) - study_spec_index(s, c, 1)) / 3.0;
      for (int b = 0; b < 12; b++) {
        if (pos[b] >= pos[c]) continue;
        double db = abs(study_spec_index(s, b, 0) - study_spec_index(s, c, 0)) / 2.0 +
                    abs(study_spec_index(s, b, 1) - study_spec_index(s, c, 1)) / 3.0;
        nearest &= dp <= db + 1e-12;
      }
    }
    CHECK(before, "every other case's predecessor runs before it");
    CHECK(nearest, "each predecessor is the nearest case run before it");
  }
  study_spec_destroy(&s);

  /* a model-fixing key: no warm start across its values */
  const char *m[] = {"case.mesh_level=coarse,medium", "heat.ambient_c=0,20,40"};
  s = parse(2, m, 0);
  if (s) {
    CHECK(study_spec_key(s, 0)->fixes_model && !study_spec_key(s, 1)->fixes_model,
          "case.mesh_level fixes the model, heat.ambient_c does not");
    int cold = 0, crosses = 0;
    for (int c = 0; c < 6; c++) {
      int p = study_spec_predecessor(s, c);
      if (p < 0) cold++;
      else crosses += study_spec_index(s, p, 0) != study_spec_index(s, c, 0);
    }
    CHECK(cold == 2 && crosses == 0, "one cold start per mesh level, no predecessor across levels (cold %d, crossing %d)", cold, crosses);
  }
  study_spec_destroy(&s);

  /* bad specs */
  expect_error("run.speed_kmh", "expected KEY=SPEC");
  expect_error("speed_kmh=1,2", "KEY must be section.key");
  expect_error("run.speed_kmh=", "no values");
  expect_error("run.speed_kmh=1,,2", "empty value");
  expect_error("run.speed_kmh=300:50:100", "reversed");
  expect_error("run.speed_kmh=100:0:300", "step must be > 0");
  expect_error("run.speed_kmh=100:-5:300", "step must be > 0");
  expect_error("run.speed_kmh=100:x:300", "'x' is not a number");
  expect_error("run.speed_kmh=100:300", "three numbers");
  const char *big[] = {"run.speed_kmh=0:1:100", "heat.ambient_c=0:1:99"};
  hb_error err = {0};
  CHECK(study_spec_parse(2, big, 0, &s, &err) < 0 && strstr(err.msg, "--force"), "10100 cases need --force");
  CHECK(study_spec_parse(2, big, 1, &s, &err) == HB_OK && study_spec_num_cases(s) == 10100, "... and run with it");
  study_spec_destroy(&s);
  const char *twice[] = {"run.speed_kmh=1", "run.speed_kmh=2"};
  CHECK(study_spec_parse(2, twice, 0, &s, &err) < 0 && strstr(err.msg, "varied twice"), "a key varied twice");
  return test_summary();
}
